# Cluster mode (protocol codec, transport, coordinator, node, compositor) arrives with issue 6.
