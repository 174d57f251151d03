#!/usr/bin/python3
"""The browser thin client (issue 19) in a real browser: headless Chromium driven through
python3-selenium against `amrvr serve` (or `amrvr coordinator --web` with 2 local nodes).

    browser_test.py AMRVR CASE [--work DIR] [--screenshot FILE.png]

Each CASE is one CTest entry (tests/CMakeLists.txt). A case passes by exiting 0; every check that
fails raises with what was expected and what came instead. Nothing here waits for a fixed time to
pass judgement: every wait polls for a condition with a generous deadline that only ends a hung
run.
"""

import argparse
import base64
import io
import json
import os
import re
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

from PIL import Image
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains

DEADLINE_S = 120  # only a hung run meets it
SIZE = (96, 72)   # the canvas: small, so the CPU renderer stays quick on two shared cores


class Failure(Exception):
    pass


def check(ok, what):
    if not ok:
        raise Failure(what)


def wait_for(condition, what, deadline_s=DEADLINE_S):
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise Failure("timed out waiting for " + what)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """`amrvr serve` (or a coordinator with --web) in the background; its URL from its stderr."""

    def __init__(self, args, work, name="server"):
        self.log_path = os.path.join(work, name + ".log")
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(args, stdout=self.log, stderr=subprocess.STDOUT)
        self.url = wait_for(self._url, "the server's URL in " + self.log_path)

    def _url(self):
        if self.proc.poll() is not None:
            raise Failure("the server ended with status %d:\n%s" % (self.proc.returncode,
                                                                   open(self.log_path).read()))
        m = re.search(r"on (https?://[^/\s]+)/", open(self.log_path).read())
        return m.group(1) if m else None

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()


def browser(extra_args=()):
    o = webdriver.ChromeOptions()
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--force-color-profile=srgb", "--window-size=1200,800", *extra_args]:
        o.add_argument(a)
    o.binary_location = "/usr/bin/chromium"
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)


def state(d, expr):
    return d.execute_script("return " + expr)


def frames(d):
    return state(d, "window.amrvr.frames")


def open_page(d, url, size=SIZE, token=None):
    d.get("%s/?size=%dx%d%s" % (url, size[0], size[1], "#token=" + token if token else ""))


def open_browsers(url, n, size=SIZE):
    """n browsers on the page, each with its first (resting) frame drawn."""
    drivers = [browser() for _ in range(n)]
    for d in drivers:
        open_page(d, url, size)
        resting(d)
    return drivers


def wait_frame(d, what, predicate=lambda f: True, after=0):
    """The first frame drawn after `after` frames that satisfies `predicate`."""
    def found():
        fs = frames(d)
        for f in fs[after:] if after < len(fs) else []:
            if predicate(f):
                return f
        return None
    return wait_for(found, what)


def resting(d, after=0):
    return wait_frame(d, "a resting (PNG) frame", lambda f: f["encoding"] == "png", after)


def drag(d, dx, dy, steps=4):
    canvas = d.find_element("id", "view")
    chain = ActionChains(d).move_to_element(canvas).click_and_hold()
    for _ in range(steps):
        chain = chain.move_by_offset(dx // steps, dy // steps)
    chain.release().perform()


def canvas_pixels(d):
    data = d.execute_script(
        "const c = document.getElementById('view');"
        "const p = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;"
        "let s = ''; for (let i = 0; i < p.length; i += 8192)"
        "  s += String.fromCharCode.apply(null, p.subarray(i, i + 8192));"
        "return [c.width, c.height, btoa(s)];")
    w, h, b64 = data
    return Image.frombytes("RGBA", (w, h), base64.b64decode(b64)).convert("RGB")


def upgrade_status(url, target):
    """The HTTP status a WebSocket upgrade of `target` gets (urllib cannot send one)."""
    host, port = url.split("//")[1].split(":")
    with socket.create_connection((host, int(port)), timeout=30) as c:
        c.sendall(("GET %s HTTP/1.1\r\nHost: %s:%s\r\nConnection: Upgrade\r\n"
                   "Upgrade: websocket\r\nSec-WebSocket-Version: 13\r\n"
                   "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n" % (target, host, port))
                  .encode())
        return int(c.recv(64).split()[1])


def render_reference(amrvr, work, view, extra, name):
    """`amrvr render` of the frame's view: the same camera, size, TF, mode and level."""
    cam = view["camera"]
    out = os.path.join(work, name)
    vec = lambda v: ",".join(repr(float(x)) for x in v)
    args = [amrvr, "render", *extra, "--size", "%dx%d" % tuple(view["size"]),
            "--eye", vec(cam["eye"]), "--center", vec(cam["center"]), "--up", vec(cam["up"]),
            "--fov", repr(float(cam["fov"])), "--mode", view["mode"],
            "--max-level", str(view["max_level"]), "--out", out, "--quiet"]
    tf = view["tf"]
    if tf["preset"] not in ("", "scene"):
        args += ["--tf", tf["preset"], "--tf-opacity", repr(float(tf["opacity"]))]
        if tf["range"] is not None:
            args += ["--tf-range", vec(tf["range"])]
    subprocess.run(args, check=True)
    return Image.open(out).convert("RGB")


def max_difference(a, b):
    check(a.size == b.size, "image sizes %s and %s differ" % (a.size, b.size))
    pa, pb = a.tobytes(), b.tobytes()
    return max(abs(x - y) for x, y in zip(pa, pb))


def distinct(img):
    return len(set(img.getdata()))


def serve_args(amrvr, dataset="preset:small", extra=()):
    return [amrvr, "serve", dataset, "--renderer", "cpu", "--http", "127.0.0.1:0", *extra]


RENDER_EXTRA = ["preset:small", "--renderer", "cpu"]


# --- the cases -----------------------------------------------------------------------------------

def case_orbit(a):
    """Open the page and drag to orbit: moving frames JPEG at the reduced size, the resting frame
    PNG at full size, its canvas pixels within 1/255 of `amrvr render` of the same view."""
    s = Server(serve_args(a.amrvr), a.work)
    d = browser()
    try:
        open_page(d, s.url)
        first = resting(d)
        check(first["width"] == SIZE[0] and first["height"] == SIZE[1],
              "first frame %dx%d, expected the canvas %dx%d" % (first["width"], first["height"], *SIZE))
        n = len(frames(d))
        drag(d, 60, 20)
        moving = wait_frame(d, "a moving frame", lambda f: f["encoding"] == "jpeg", n)
        check(moving["width"] == SIZE[0] // 2 and moving["height"] == SIZE[1] // 2,
              "moving frame %dx%d, expected half the canvas" % (moving["width"], moving["height"]))
        check(moving["view"]["camera"]["eye"] != first["view"]["camera"]["eye"],
              "the drag did not move the camera")
        rest = resting(d, frames(d).index(moving) + 1)
        # Wait until the resting frame is the last one drawn (nothing newer on its way).
        wait_for(lambda: frames(d)[-1]["id"] == rest["id"] or frames(d)[-1]["encoding"] == "png",
                 "the resting frame to be the last")
        rest = frames(d)[-1]
        page = canvas_pixels(d)
        ref = render_reference(a.amrvr, a.work, rest["view"], RENDER_EXTRA, "orbit_ref.png")
        diff = max_difference(page, ref)
        print("resting frame vs amrvr render: max difference %d/255, %d colours" % (diff, distinct(ref)))
        check(distinct(ref) > 10, "the reference image is nearly uniform: the test would prove nothing")
        check(diff <= 1, "canvas differs from `amrvr render` by %d/255 (at most 1 allowed)" % diff)
        hud = d.find_element("id", "hud").text
        check("ms" in hud and "png" in hud, "HUD shows no timings: %r" % hud)
        check(state(d, "window.amrvr.errors.length") == 0, "errors: %s" % state(d, "window.amrvr.errors"))
    finally:
        d.quit()
        s.stop()


def case_two_browsers(a):
    """Two browsers at once, each with its own camera, each get their own view."""
    s = Server(serve_args(a.amrvr), a.work)
    d1, d2 = open_browsers(s.url, 2)
    try:
        n1, n2 = len(frames(d1)), len(frames(d2))
        d1.execute_script("window.amrvr.send({key: 'x', moving: false})")
        d2.execute_script("window.amrvr.send({key: 'z', moving: false})")
        f1 = resting(d1, n1)
        f2 = resting(d2, n2)
        e1, e2 = f1["view"]["camera"]["eye"], f2["view"]["camera"]["eye"]
        check(e1 != e2, "both browsers got the same camera %s" % e1)
        # Looking along -x and along -z: the eyes sit on the +x and +z sides of the centre.
        c = f1["view"]["camera"]["center"]
        check(e1[0] > c[0] and abs(e1[2] - c[2]) < 1e-9, "browser 1's eye %s is not on the +x side" % e1)
        check(e2[2] > c[2] and abs(e2[0] - c[0]) < 1e-9, "browser 2's eye %s is not on the +z side" % e2)
        p1, p2 = canvas_pixels(d1), canvas_pixels(d2)
        check(max_difference(p1, p2) > 8, "the two views show the same image")
        r1 = render_reference(a.amrvr, a.work, f1["view"], RENDER_EXTRA, "two_1.png")
        r2 = render_reference(a.amrvr, a.work, f2["view"], RENDER_EXTRA, "two_2.png")
        check(max_difference(p1, r1) <= 1 and max_difference(p2, r2) <= 1,
              "a browser shows another view than its own camera's")
    finally:
        d1.quit()
        d2.quit()
        s.stop()


def case_token(a):
    """A page with the wrong token is refused; the right token gets frames; a non-loopback
    address without a token file is refused at start."""
    token_file = os.path.join(a.work, "token")
    token = base64.b16encode(os.urandom(16)).decode().lower()
    with open(token_file, "w") as f:
        f.write(token + "\n")
    bad = subprocess.run([a.amrvr, "serve", "preset:small", "--http", "0.0.0.0:0"],
                         capture_output=True, text=True)
    check(bad.returncode == 1 and "--token-file" in bad.stderr,
          "0.0.0.0 without a token: status %d, %r" % (bad.returncode, bad.stderr))
    s = Server(serve_args(a.amrvr, extra=["--token-file", token_file]), a.work)
    d = browser()
    try:
        open_page(d, s.url, token="0" * len(token))
        # Refused sockets close, and the page retries: count its tries, not its time.
        wait_for(lambda: "reconnecting" in d.find_element("id", "status").text, "the refusal")
        check(state(d, "window.amrvr.connects") == 0 and not frames(d),
              "a wrong token got a connection")
        status = upgrade_status(s.url, "/ws?token=nope")
        check(status == 403, "wrong token: HTTP %d, expected 403" % status)
        d.get("about:blank")
        open_page(d, s.url, token=token)
        resting(d)
    finally:
        d.quit()
        s.stop()


def case_reconnect(a):
    """Kill the server and start it again: the page reconnects by itself with its view."""
    port = free_port()
    args = serve_args(a.amrvr)
    args[args.index("127.0.0.1:0")] = "127.0.0.1:%d" % port
    s = Server(args, a.work, "server1")
    d = browser()
    try:
        open_page(d, s.url)
        resting(d)
        d.execute_script("window.amrvr.send({key: 'y', moving: false})")
        before = wait_frame(d, "the y view", lambda f: abs(f["view"]["camera"]["eye"][0] -
                                                           f["view"]["camera"]["center"][0]) < 1e-9)
        s.proc.kill()
        s.proc.wait()
        s.stop()
        wait_for(lambda: not state(d, "window.amrvr.connected"), "the page to see the server go")
        n = len(frames(d))
        s = Server(args, a.work, "server2")
        after = resting(d, n)
        check(state(d, "window.amrvr.connects") == 2, "connects %d, expected 2" %
              state(d, "window.amrvr.connects"))
        check(after["view"]["camera"] == before["view"]["camera"],
              "the reconnected page lost its camera: %s vs %s" % (after["view"]["camera"],
                                                                  before["view"]["camera"]))
    finally:
        d.quit()
        s.stop()


def case_bad_messages(a):
    """Bad messages are answered with an error to their sender only; nobody else is disturbed.
    Unknown paths get 404."""
    s = Server(serve_args(a.amrvr), a.work)
    bad, good = open_browsers(s.url, 2)
    try:
        for path in ("/nope", "/../CMakeLists.txt", "/index.html/x", "/ws2"):
            try:
                urllib.request.urlopen(s.url + path)
                raise Failure(path + " was served")
            except urllib.error.HTTPError as e:
                check(e.code == 404, "%s: HTTP %d, expected 404" % (path, e.code))
        messages = ["{not json", "[1, 2]", '{"size": [1, 1]}', '{"mode": "xray"}',
                    '{"tf": {"preset": "rainbow"}}', '{"max_level": 99}', '{"step": 2}',
                    '{"camera": {"eye": [0.5, 0.5, 0.5], "center": [0.5, 0.5, 0.5], '
                    '"up": [0, 0, 1], "fov": 30}}', '{"zoom": 1e300}']
        for m in messages:
            bad.execute_script("window.amrvr.sendRaw(arguments[0])", m)
        wait_for(lambda: state(bad, "window.amrvr.errors.length") >= len(messages),
                 "an error for each bad message")
        errors = state(bad, "window.amrvr.errors")
        for key in ("not valid JSON", "size", "mode", "tf.preset", "max_level", "time series", "camera"):
            check(any(key in e for e in errors), "no error names %r: %s" % (key, errors))
        n = len(frames(good))
        drag(good, 40, 0)
        resting(good, n)
        check(state(good, "window.amrvr.errors.length") == 0,
              "the other browser got errors: %s" % state(good, "window.amrvr.errors"))
        # The bad browser's view is intact too: it still renders.
        n = len(frames(bad))
        bad.execute_script("window.amrvr.send({key: 'x', moving: false})")
        resting(bad, n)
        # A message over the size limit closes only that connection (the page reconnects).
        bad.execute_script("window.amrvr.sendRaw('{\"pad\": \"' + 'x'.repeat(70000) + '\"}')")
        wait_for(lambda: state(bad, "window.amrvr.connects") == 2, "the oversized sender to reconnect")
        n = len(frames(good))
        good.execute_script("window.amrvr.send({key: 'z', moving: false})")
        resting(good, n)
    finally:
        bad.quit()
        good.quit()
        s.stop()


def case_tls(a):
    """HTTPS and WSS with --tls-cert/--tls-key (a self-signed certificate made here)."""
    cert, key = os.path.join(a.work, "cert.pem"), os.path.join(a.work, "key.pem")
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", key,
                    "-out", cert, "-days", "1", "-subj", "/CN=127.0.0.1"],
                   check=True, capture_output=True)
    s = Server(serve_args(a.amrvr, extra=["--tls-cert", cert, "--tls-key", key]), a.work)
    check(s.url.startswith("https://"), "TLS server announced %s" % s.url)
    d = browser(["--ignore-certificate-errors"])
    try:
        open_page(d, s.url)
        resting(d)
        check(state(d, "location.protocol") == "https:", "not https")
        try:
            urllib.request.urlopen(s.url.replace("https:", "http:") + "/", timeout=10)
            raise Failure("plain HTTP was answered by the TLS server")
        except (urllib.error.URLError, ConnectionError, OSError):
            pass
    finally:
        d.quit()
        s.stop()


def case_coordinator(a):
    """The same page against `amrvr coordinator --web` with 2 local nodes: frames from the
    cluster, moving JPEG, resting PNG within 1/255 of `amrvr render` (Vulkan) of the view."""
    listen = "tcp://127.0.0.1:%d" % free_port()
    log_path = os.path.join(a.work, "coordinator.log")
    log = open(log_path, "w")
    coord = subprocess.Popen([a.amrvr, "coordinator", "--listen", listen, "--nodes", "2",
                              "--web", "127.0.0.1:0", "preset:small"],
                             stdout=log, stderr=subprocess.STDOUT)
    env = dict(os.environ, LP_NUM_THREADS="1")
    nodes = [subprocess.Popen([a.amrvr, "node", "--connect", listen, "--name", "n%d" % i],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
             for i in range(2)]
    d = None
    try:
        def url():
            if coord.poll() is not None:
                raise Failure("the coordinator ended:\n" + open(log_path).read())
            m = re.search(r"on (https?://[^/\s]+)/", open(log_path).read())
            return m.group(1) if m else None
        base = wait_for(url, "the coordinator's URL")
        d = browser()
        open_page(d, base)
        resting(d)
        n = len(frames(d))
        drag(d, 60, 20)
        wait_frame(d, "a moving frame", lambda f: f["encoding"] == "jpeg", n)
        wait_for(lambda: frames(d)[-1]["encoding"] == "png", "the resting frame")
        rest = frames(d)[-1]
        ref = render_reference(a.amrvr, a.work, rest["view"], ["preset:small", "--renderer", "vulkan"],
                               "coordinator_ref.png")
        diff = max_difference(canvas_pixels(d), ref)
        print("coordinator resting frame vs amrvr render: max difference %d/255" % diff)
        check(diff <= 1, "canvas differs from `amrvr render` by %d/255" % diff)
    finally:
        if d:
            d.quit()
        coord.terminate()
        coord.wait(timeout=30)
        for p in nodes:
            p.terminate()
        for p in nodes:
            p.wait(timeout=30)
        log.close()


def case_screenshot(a):
    """The README's picture of the page: 800×600, a drag, then the resting frame."""
    s = Server([a.amrvr, "serve", "preset:bubble", "--http", "127.0.0.1:0", "--size", "800x600",
                "--tf", "magma", "--tf-opacity", "0.6"], a.work)
    d = browser(["--window-size=1130,780"])
    try:
        open_page(d, s.url, size=(800, 600))
        resting(d)
        n = len(frames(d))
        drag(d, 120, -40)
        wait_frame(d, "a moving frame", lambda f: f["encoding"] == "jpeg", n)
        wait_for(lambda: frames(d)[-1]["encoding"] == "png", "the resting frame")
        d.save_screenshot(a.screenshot)
        print("wrote " + a.screenshot)
    finally:
        d.quit()
        s.stop()


BENCH_JS = """
const [seconds, moving] = arguments;
const a = window.amrvr, start = performance.now(), first = a.frames.length;
a.benchDone = false;
if (moving) {
  // Open loop, as a dragging hand: one orbit step per animation frame.
  const step = () => {
    if (performance.now() - start < seconds * 1000) { a.motion({orbit: [4, 0]}); requestAnimationFrame(step); }
    else a.benchDone = true;
  };
  requestAnimationFrame(step);
} else {
  // Closed loop: the next resting request once the frame of the last one is shown.
  let sent = 0;
  const next = () => {
    if (performance.now() - start >= seconds * 1000) { a.benchDone = true; return; }
    if (sent === 0 || a.lastDrawnId >= sent) sent = a.send({orbit: [4, 0], moving: false});
    setTimeout(next, 1);
  };
  next();
}
a.benchFirst = first;
a.benchStart = start;
"""


def bench_result(d):
    fs = state(d, "window.amrvr.frames.slice(window.amrvr.benchFirst)")
    start = state(d, "window.amrvr.benchStart")
    fs = [f for f in fs if f["shown_at"] >= start]
    if len(fs) < 2:
        return None
    span = (fs[-1]["shown_at"] - fs[0]["shown_at"]) / 1000.0
    lat = sorted(f["input_to_frame_ms"] for f in fs if f["input_to_frame_ms"] is not None)
    over = sorted(f["input_to_frame_ms"] - f["render_ms"] for f in fs
                  if f["input_to_frame_ms"] is not None)
    rtt = sorted(f["round_trip_ms"] for f in fs if f["round_trip_ms"] is not None)
    med = lambda v: v[len(v) // 2] if v else float("nan")
    return {"fps": (len(fs) - 1) / span if span > 0 else float("nan"),
            "bytes": sum(f["bytes"] for f in fs) / len(fs),
            "render": med(sorted(f["render_ms"] for f in fs)),
            "latency": med(lat), "over": med(over), "rtt": med(rtt), "enc": fs[-1]["encoding"],
            "size": "%dx%d" % (fs[-1]["width"], fs[-1]["height"])}


def case_bench(a):
    """Not a test: frames/s, bytes per frame and latency at 800x600 on loopback, 1 and 4 browsers,
    moving and resting, printed as a table (README: Web client)."""
    seconds = 15
    s = Server([a.amrvr, "serve", a.dataset, "--http", "127.0.0.1:0", "--size", "800x600",
                *a.serve_args.split()], a.work)
    drivers = open_browsers(s.url, 4, (800, 600))
    rows = []
    try:
        for n in (1, 4):
            for moving in (True, False):
                for d in drivers[:n]:
                    d.execute_script(BENCH_JS, seconds, moving)
                for d in drivers[:n]:
                    wait_for(lambda: state(d, "window.amrvr.benchDone"), "the bench")
                time.sleep(1.0)  # let the last frames land
                res = [bench_result(d) for d in drivers[:n]]
                res = [r for r in res if r]
                rows.append((n, "moving" if moving else "resting", res))
                for d in drivers[:n]:
                    d.execute_script("window.amrvr.rest()")
                for d in drivers[:n]:
                    resting(d, len(frames(d)) - 1)
    finally:
        for d in drivers:
            d.quit()
        s.stop()
    print("| browsers | camera | frame | frames/s (each) | bytes/frame | render ms | round trip ms "
          "| input→frame ms | input→frame − render ms |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n, what, res in rows:
        if not res:
            print("| %d | %s | fewer than 2 frames per browser in %d s | | | | | | |" % (n, what, seconds))
            continue
        avg = lambda k: sum(r[k] for r in res) / len(res)
        print("| %d | %s | %s %s | %.2f | %.0f | %.0f | %.0f | %.0f | %.0f |" % (
            n, what, res[0]["enc"], res[0]["size"], avg("fps"), avg("bytes"), avg("render"),
            avg("rtt"), avg("latency"), avg("over")))


CASES = {name[5:]: f for name, f in globals().items() if name.startswith("case_")}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("amrvr")
    p.add_argument("case", choices=sorted(CASES))
    p.add_argument("--work")
    p.add_argument("--screenshot", default="web_page.png")
    p.add_argument("--dataset", default="preset:small")
    p.add_argument("--serve-args", default="", help="extra serve options, one string")
    a = p.parse_args()
    with tempfile.TemporaryDirectory(prefix="amrvr-web-") as tmp:
        a.work = a.work or tmp
        os.makedirs(a.work, exist_ok=True)
        try:
            CASES[a.case](a)
        except Failure as e:
            print("FAILED: " + str(e), file=sys.stderr)
            return 1
    print("passed: " + a.case)
    return 0


if __name__ == "__main__":
    sys.exit(main())
