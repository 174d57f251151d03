// GLFW window, surface, swapchain and present (see window.hpp for why the frame goes through the
// host). One frame in flight: present() waits for its own submission, the renderer is
// synchronous anyway, and it keeps semaphore reuse trivially correct.
#include "vk/window.hpp"

#include "core/error.hpp"
#include "vk/memory.hpp"
#include "vk/raii.hpp"
#include "vk/resources.hpp"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace amrvr::vk {

namespace {

int g_glfw_users = 0; // Windows alive; GLFW is terminated with the last one
bool g_glfw_ready = false;

void glfw_error(int code, const char* text) {
  std::fprintf(stderr, "glfw error %d: %s\n", code, text ? text : "");
}

void ensure_glfw() {
  if (g_glfw_ready) return;
  glfwSetErrorCallback(&glfw_error);
  if (glfwInit() != GLFW_TRUE)
    throw std::runtime_error("cannot open a window: GLFW could not initialise (is DISPLAY set? "
                             "headless machines can run the viewer under xvfb-run)");
  if (glfwVulkanSupported() != GLFW_TRUE) {
    glfwTerminate();
    throw std::runtime_error(
        "cannot open a window: GLFW found no Vulkan loader with surface support");
  }
  g_glfw_ready = true;
}

} // namespace

std::vector<std::string> Window::required_instance_extensions() {
  ensure_glfw();
  std::uint32_t n = 0;
  const char** names = glfwGetRequiredInstanceExtensions(&n);
  if (names == nullptr)
    throw std::runtime_error("cannot open a window: GLFW lists no Vulkan surface extensions");
  return {names, names + n};
}

struct Window::Impl {
  Context& ctx;
  ContextImpl& c;
  GLFWwindow* window = nullptr;
  bool vsync = true;
  ::vk::raii::SurfaceKHR surface{nullptr};
  ::vk::SurfaceFormatKHR format{};
  ::vk::PresentModeKHR present_mode = ::vk::PresentModeKHR::eFifo;
  bool can_capture = false;
  ::vk::raii::SwapchainKHR swapchain{nullptr};
  std::vector<::vk::Image> images;
  std::vector<::vk::raii::Semaphore> rendered; // one per swapchain image: present waits on it
  ::vk::Extent2D extent{0, 0};
  bool rebuild = true;
  int builds = 0;

  ::vk::raii::CommandPool pool{nullptr};
  ::vk::raii::CommandBuffer cmd{nullptr};
  ::vk::raii::Fence fence{nullptr};
  ::vk::raii::Semaphore acquired{nullptr};

  // The frame as uploaded: staging buffer -> source image -> blit to the swapchain image.
  Buffer staging;
  ::vk::raii::Image source{nullptr};
  Allocation source_memory;
  int source_w = 0, source_h = 0;
  Buffer readback;
  std::vector<std::uint8_t> captured;
  int captured_w = 0, captured_h = 0;

  Impl(Context& context, const WindowOptions& o) : ctx(context), c(context.impl()), vsync(o.vsync) {
    ensure_glfw();
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
    glfwWindowHint(GLFW_SCALE_TO_MONITOR, GLFW_TRUE); // high-DPI: a usable window size in points
    window = glfwCreateWindow(o.width, o.height, o.title.c_str(), nullptr, nullptr);
    if (window == nullptr)
      throw std::runtime_error("cannot open a window: glfwCreateWindow failed");
    ++g_glfw_users;
    VkSurfaceKHR raw = VK_NULL_HANDLE;
    const VkResult r =
        glfwCreateWindowSurface(static_cast<VkInstance>(*c.instance), window, nullptr, &raw);
    if (r != VK_SUCCESS)
      throw std::runtime_error("cannot open a window: glfwCreateWindowSurface failed: " +
                               ::vk::to_string(static_cast<::vk::Result>(r)));
    surface = ::vk::raii::SurfaceKHR(c.instance, raw);
    if (!c.physical.getSurfaceSupportKHR(c.queue_family, *surface))
      throw std::runtime_error("cannot open a window: queue family " +
                               std::to_string(c.queue_family) + " of '" + ctx.device().name +
                               "' cannot present to this surface");

    const auto formats = c.physical.getSurfaceFormatsKHR(*surface);
    if (formats.empty())
      throw std::runtime_error("cannot open a window: the surface offers no formats");
    // UNORM, not SRGB: the bytes shown are the bytes `render --out` writes to its PNG.
    const ::vk::Format preferred[] = {::vk::Format::eB8G8R8A8Unorm, ::vk::Format::eR8G8B8A8Unorm};
    bool found = false;
    for (const auto want : preferred)
      for (const auto& f : formats)
        if (!found && f.format == want) {
          format = f;
          found = true;
        }
    if (!found)
      throw std::runtime_error("cannot open a window: the surface offers neither B8G8R8A8_UNORM "
                               "nor R8G8B8A8_UNORM (first: " +
                               ::vk::to_string(formats.front().format) + ")");
    const auto features = c.physical.getFormatProperties(format.format).optimalTilingFeatures;
    if (!(features & ::vk::FormatFeatureFlagBits::eBlitDst))
      throw std::runtime_error("cannot open a window: " + ::vk::to_string(format.format) +
                               " cannot be a blit destination");
    const auto src =
        c.physical.getFormatProperties(::vk::Format::eR8G8B8A8Unorm).optimalTilingFeatures;
    if (!(src & ::vk::FormatFeatureFlagBits::eBlitSrc) ||
        !(src & ::vk::FormatFeatureFlagBits::eSampledImageFilterLinear))
      throw std::runtime_error(
          "cannot open a window: R8G8B8A8_UNORM cannot be a linearly filtered blit source");

    pool = ::vk::raii::CommandPool(
        c.device, {::vk::CommandPoolCreateFlagBits::eResetCommandBuffer, c.queue_family});
    c.set_debug_name(*pool, "window command pool");
    ::vk::raii::CommandBuffers cmds(c.device, {*pool, ::vk::CommandBufferLevel::ePrimary, 1});
    cmd = std::move(cmds.front());
    fence = ::vk::raii::Fence(c.device, ::vk::FenceCreateInfo{});
    acquired = ::vk::raii::Semaphore(c.device, ::vk::SemaphoreCreateInfo{});
    c.set_debug_name(*acquired, "swapchain acquire semaphore");
  }

  ~Impl() {
    if (*c.device) c.device.waitIdle();
    if (source_memory) c.memory->free(source_memory);
    source = nullptr;
    rendered.clear();
    swapchain = nullptr;
    surface = nullptr;
    if (window != nullptr) {
      glfwDestroyWindow(window);
      if (--g_glfw_users == 0 && g_glfw_ready) {
        glfwTerminate();
        g_glfw_ready = false;
      }
    }
  }

  ::vk::PresentModeKHR choose_present_mode() const {
    if (vsync) return ::vk::PresentModeKHR::eFifo; // always available
    const auto modes = c.physical.getSurfacePresentModesKHR(*surface);
    for (const auto want : {::vk::PresentModeKHR::eMailbox, ::vk::PresentModeKHR::eImmediate})
      if (std::find(modes.begin(), modes.end(), want) != modes.end()) return want;
    return ::vk::PresentModeKHR::eFifo;
  }

  // Returns false when the surface has no area (minimized).
  bool build_swapchain() {
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window, &fw, &fh);
    if (fw <= 0 || fh <= 0) return false;
    const auto caps = c.physical.getSurfaceCapabilitiesKHR(*surface);
    ::vk::Extent2D e = caps.currentExtent;
    if (e.width == 0xFFFFFFFFU)
      e = ::vk::Extent2D{static_cast<std::uint32_t>(fw), static_cast<std::uint32_t>(fh)};
    e.width = std::clamp(e.width, caps.minImageExtent.width, caps.maxImageExtent.width);
    e.height = std::clamp(e.height, caps.minImageExtent.height, caps.maxImageExtent.height);
    if (e.width == 0 || e.height == 0) return false;
    if (!(caps.supportedUsageFlags & ::vk::ImageUsageFlagBits::eTransferDst))
      throw std::runtime_error("cannot present: swapchain images cannot be transfer destinations");
    can_capture =
        static_cast<bool>(caps.supportedUsageFlags & ::vk::ImageUsageFlagBits::eTransferSrc);
    ::vk::ImageUsageFlags usage = ::vk::ImageUsageFlagBits::eTransferDst;
    if (can_capture) usage |= ::vk::ImageUsageFlagBits::eTransferSrc;
    std::uint32_t count = std::max(caps.minImageCount + 1, 2U);
    if (caps.maxImageCount > 0) count = std::min(count, caps.maxImageCount);
    present_mode = choose_present_mode();
    const ::vk::CompositeAlphaFlagBitsKHR alpha =
        (caps.supportedCompositeAlpha & ::vk::CompositeAlphaFlagBitsKHR::eOpaque)
            ? ::vk::CompositeAlphaFlagBitsKHR::eOpaque
            : ::vk::CompositeAlphaFlagBitsKHR::eInherit;
    ::vk::SwapchainCreateInfoKHR ci{{},
                                    *surface,
                                    count,
                                    format.format,
                                    format.colorSpace,
                                    e,
                                    1,
                                    usage,
                                    ::vk::SharingMode::eExclusive,
                                    {},
                                    caps.currentTransform,
                                    alpha,
                                    present_mode,
                                    VK_TRUE,
                                    *swapchain};
    c.device.waitIdle();
    ::vk::raii::SwapchainKHR fresh(c.device, ci);
    rendered.clear();
    swapchain = std::move(fresh);
    c.set_debug_name(*swapchain, "swapchain");
    images = swapchain.getImages();
    for (std::size_t i = 0; i < images.size(); ++i) {
      rendered.emplace_back(c.device, ::vk::SemaphoreCreateInfo{});
      c.set_debug_name(*rendered.back(), "swapchain image " + std::to_string(i) + " rendered");
    }
    extent = e;
    rebuild = false;
    ++builds;
    return true;
  }

  void ensure_source(int w, int h) {
    const std::uint64_t bytes = std::uint64_t(w) * std::uint64_t(h) * 4;
    if (staging.size() < bytes)
      staging = Buffer(ctx, bytes, ::vk::BufferUsageFlagBits::eTransferSrc, MemoryUsage::Upload,
                       "window frame staging");
    if (w == source_w && h == source_h && *source) return;
    c.device.waitIdle();
    if (source_memory) c.memory->free(source_memory);
    source = nullptr;
    ::vk::ImageCreateInfo ci{
        {},
        ::vk::ImageType::e2D,
        ::vk::Format::eR8G8B8A8Unorm,
        ::vk::Extent3D{static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h), 1},
        1,
        1,
        ::vk::SampleCountFlagBits::e1,
        ::vk::ImageTiling::eOptimal,
        ::vk::ImageUsageFlagBits::eTransferDst | ::vk::ImageUsageFlagBits::eTransferSrc};
    source = ::vk::raii::Image(c.device, ci);
    source_memory = c.memory->allocate(source.getMemoryRequirements(), MemoryUsage::GpuOnly,
                                       ResourceKind::Optimal, "window frame image");
    source.bindMemory(source_memory.memory(), source_memory.offset);
    c.set_debug_name(*source, "window frame image");
    source_w = w;
    source_h = h;
  }

  bool present(const std::uint8_t* rgba, int w, int h, bool capture) {
    AMRVR_ASSERT_MSG(w > 0 && h > 0, "Window::present: empty image"); // the viewer never makes one
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window, &fw, &fh);
    if (fw <= 0 || fh <= 0) return false; // minimized
    if (static_cast<std::uint32_t>(fw) != extent.width ||
        static_cast<std::uint32_t>(fh) != extent.height)
      rebuild = true;
    if (rebuild && !build_swapchain()) return false;
    if (capture && !can_capture)
      throw std::runtime_error("screenshot: this surface's images cannot be read back");

    std::uint32_t index = 0;
    try {
      const auto [result, i] = swapchain.acquireNextImage(UINT64_MAX, *acquired, nullptr);
      if (result == ::vk::Result::eSuboptimalKHR) rebuild = true; // still usable for this frame
      index = i;
    } catch (const ::vk::OutOfDateKHRError&) {
      rebuild = true;
      return false;
    }

    ensure_source(w, h);
    std::memcpy(staging.mapped(), rgba, std::size_t(w) * std::size_t(h) * 4);
    const ::vk::Image dst = images[index];
    const auto captured_bytes = std::uint64_t(extent.width) * extent.height * 4;
    if (capture && readback.size() < captured_bytes)
      readback = Buffer(ctx, captured_bytes, ::vk::BufferUsageFlagBits::eTransferDst,
                        MemoryUsage::Readback, "window screenshot readback");

    using S = ::vk::PipelineStageFlagBits2;
    using A = ::vk::AccessFlagBits2;
    using L = ::vk::ImageLayout;
    cmd.reset();
    cmd.begin(::vk::CommandBufferBeginInfo{::vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
    const ::vk::CommandBuffer cb = *cmd;
    transition(cb, *source, L::eUndefined, L::eTransferDstOptimal, S::eNone, A::eNone, S::eCopy,
               A::eTransferWrite);
    const ::vk::BufferImageCopy region{
        0,         0,
        0,         {::vk::ImageAspectFlagBits::eColor, 0, 0, 1},
        {0, 0, 0}, {static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h), 1}};
    cb.copyBufferToImage(staging.handle(), *source, L::eTransferDstOptimal, region);
    transition(cb, *source, L::eTransferDstOptimal, L::eTransferSrcOptimal, S::eCopy,
               A::eTransferWrite, S::eBlit, A::eTransferRead);
    // The acquire semaphore is waited on at eBlit below, so the layout change happens after it.
    transition(cb, dst, L::eUndefined, L::eTransferDstOptimal, S::eBlit, A::eNone, S::eBlit,
               A::eTransferWrite);
    const ::vk::ImageBlit blit{
        {::vk::ImageAspectFlagBits::eColor, 0, 0, 1},
        {::vk::Offset3D{0, 0, 0}, ::vk::Offset3D{w, h, 1}},
        {::vk::ImageAspectFlagBits::eColor, 0, 0, 1},
        {::vk::Offset3D{0, 0, 0},
         ::vk::Offset3D{static_cast<int>(extent.width), static_cast<int>(extent.height), 1}}};
    // Same size: nearest is an exact copy (only the channel order may change); else enlarge.
    const bool same = static_cast<std::uint32_t>(w) == extent.width &&
                      static_cast<std::uint32_t>(h) == extent.height;
    cb.blitImage(*source, L::eTransferSrcOptimal, dst, L::eTransferDstOptimal, blit,
                 same ? ::vk::Filter::eNearest : ::vk::Filter::eLinear);
    if (capture) {
      transition(cb, dst, L::eTransferDstOptimal, L::eTransferSrcOptimal, S::eBlit,
                 A::eTransferWrite, S::eCopy, A::eTransferRead);
      const ::vk::BufferImageCopy back{0,         0,
                                       0,         {::vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                                       {0, 0, 0}, {extent.width, extent.height, 1}};
      cb.copyImageToBuffer(dst, L::eTransferSrcOptimal, readback.handle(), back);
      transition(cb, dst, L::eTransferSrcOptimal, L::ePresentSrcKHR, S::eCopy, A::eTransferRead,
                 S::eNone, A::eNone);
    } else {
      transition(cb, dst, L::eTransferDstOptimal, L::ePresentSrcKHR, S::eBlit, A::eTransferWrite,
                 S::eNone, A::eNone);
    }
    cmd.end();

    const ::vk::SemaphoreSubmitInfo wait{*acquired, 0, S::eBlit};
    const ::vk::CommandBufferSubmitInfo cbi{cb};
    const ::vk::SemaphoreSubmitInfo signal{*rendered[index], 0, S::eAllCommands};
    c.queue.submit2(::vk::SubmitInfo2{{}, wait, cbi, signal}, *fence);
    wait_fence(c, fence, "window frame fence");
    c.device.resetFences(*fence);

    if (capture) {
      captured.resize(captured_bytes);
      std::memcpy(captured.data(), readback.mapped(), captured_bytes);
      if (format.format == ::vk::Format::eB8G8R8A8Unorm)
        for (std::size_t p = 0; p < captured.size(); p += 4)
          std::swap(captured[p], captured[p + 2]);
      for (std::size_t p = 3; p < captured.size(); p += 4)
        captured[p] = 255;
      captured_w = static_cast<int>(extent.width);
      captured_h = static_cast<int>(extent.height);
    }

    const ::vk::SwapchainKHR sc = *swapchain;
    const ::vk::Semaphore done = *rendered[index];
    const ::vk::PresentInfoKHR pi{done, sc, index};
    try {
      const ::vk::Result pr = c.queue.presentKHR(pi);
      if (pr == ::vk::Result::eSuboptimalKHR) rebuild = true;
    } catch (const ::vk::OutOfDateKHRError&) {
      rebuild = true;
    }
    return true;
  }
};

Window::Window(Context& ctx, const WindowOptions& options)
    : impl_(std::make_unique<Impl>(ctx, options)) {}
Window::~Window() = default;

GLFWwindow* Window::handle() const {
  return impl_->window;
}
void Window::framebuffer_size(int& w, int& h) const {
  glfwGetFramebufferSize(impl_->window, &w, &h);
}
void Window::set_vsync(bool on) {
  if (impl_->vsync == on) return;
  impl_->vsync = on;
  impl_->rebuild = true;
}
bool Window::vsync() const {
  return impl_->vsync;
}
const char* Window::present_mode_name() const {
  switch (impl_->present_mode) {
  case ::vk::PresentModeKHR::eFifo:
    return "fifo (vsync)";
  case ::vk::PresentModeKHR::eMailbox:
    return "mailbox";
  case ::vk::PresentModeKHR::eImmediate:
    return "immediate";
  default:
    return "other";
  }
}
bool Window::present(const std::uint8_t* rgba, int w, int h, bool capture) {
  return impl_->present(rgba, w, h, capture);
}
const std::vector<std::uint8_t>& Window::captured() const {
  return impl_->captured;
}
int Window::captured_width() const {
  return impl_->captured_w;
}
int Window::captured_height() const {
  return impl_->captured_h;
}
int Window::swapchain_builds() const {
  return impl_->builds;
}

} // namespace amrvr::vk
