#pragma once
// Every GPU test runs on a Context with the validation layer on, and any validation warning or
// error fails it, including those raised while the context is destroyed (leaked objects). No
// Vulkan device is a failure, not a skip: CI has lavapipe.
#include "vk/context.hpp"

#include <doctest/doctest.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace amrvr::test {

inline std::unique_ptr<vk::Context> make_test_context(vk::ContextOptions options = {}) {
  options.validation = true;
  try {
    return std::make_unique<vk::Context>(options);
  } catch (const std::exception& e) {
    FAIL("GPU tests need a Vulkan 1.3 device with the validation layer (CI uses lavapipe: "
         "apt-get install mesa-vulkan-drivers vulkan-validationlayers): "
         << std::string(e.what()));
    throw; // not reached: FAIL ends the test
  }
}

inline void check_no_validation_messages(const vk::ValidationLog& log) {
  const auto messages = log.kept();
  for (const auto& m : messages)
    INFO(m);
  if (log.count() != 0) {
    std::string all;
    for (const auto& m : messages)
      all += m + "\n";
    FAIL_CHECK(log.count() << " validation message(s):\n" << all);
  }
  CHECK(log.count() == 0);
}

// TEST_CASE_FIXTURE(GpuFixture, "...") { use ctx(); }. Test-local Vulkan objects die before the
// fixture, the context dies next, then the log is checked.
class GpuFixture {
public:
  GpuFixture() : ctx_(make_test_context()), log_(ctx_->validation_log()) {}
  ~GpuFixture() {
    ctx_.reset();
    check_no_validation_messages(*log_);
  }
  GpuFixture(const GpuFixture&) = delete;
  GpuFixture& operator=(const GpuFixture&) = delete;

  [[nodiscard]] vk::Context& ctx() { return *ctx_; }

private:
  std::unique_ptr<vk::Context> ctx_;
  std::shared_ptr<const vk::ValidationLog> log_;
};

} // namespace amrvr::test
