#pragma once
// The viewer's window (issue 5): a GLFW window, its Vulkan surface and swapchain, and present()
// of a finished RGBA8 image. The renderer never knows about it: SliceRenderer renders offscreen as
// for `amrvr render`, the viewer composites the image over the background on the host, and the
// window copies it through a staging buffer into an image and blits it (linear filter: this is
// where a reduced-resolution frame is enlarged, the paper's "pixel zoom") to the acquired
// swapchain image. So every frame goes through host memory once; on lavapipe that is where it
// lives anyway, on a discrete GPU it costs one upload per frame.
//
// Handles resize (the swapchain is rebuilt when the framebuffer size changes or the surface says
// it is out of date), minimize (present() returns false for a zero-sized framebuffer), vsync on or
// off (FIFO, else MAILBOX or IMMEDIATE when the surface offers one) and high-DPI screens (the
// framebuffer size in pixels, not the window size in screen coordinates, sizes the swapchain).
//
// GLFW is initialised by required_instance_extensions() (call it before making the Context, whose
// options must carry those extensions and swapchain = true) and terminated by the last Window.
#include "vk/context.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

struct GLFWwindow;

namespace amrvr::vk {

struct WindowOptions {
  int width = 800, height = 600; // screen coordinates
  std::string title = "amrvr";
  bool vsync = true;
};

class Window {
public:
  // Initialises GLFW (once) and lists the instance extensions its surfaces need. Throws
  // std::runtime_error when there is no display or GLFW has no Vulkan support.
  static std::vector<std::string> required_instance_extensions();

  Window(Context& ctx, const WindowOptions& options);
  ~Window();
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  [[nodiscard]] GLFWwindow* handle() const;
  // Framebuffer size in pixels (0×0 while minimized).
  void framebuffer_size(int& w, int& h) const;
  void set_vsync(bool on); // takes effect with the next present (the swapchain is rebuilt)
  [[nodiscard]] bool vsync() const;
  [[nodiscard]] const char* present_mode_name() const;

  // Shows `rgba` (w×h pixels, 8-bit RGBA, row 0 at the top) stretched over the whole framebuffer.
  // Returns false (and shows nothing) when minimized or when the swapchain had to be rebuilt
  // first; the caller simply tries again next frame. With `capture`, the presented pixels are read
  // back and kept (captured()).
  bool present(const std::uint8_t* rgba, int w, int h, bool capture = false);
  // The last captured frame: RGBA8, row 0 at the top, at the framebuffer size.
  [[nodiscard]] const std::vector<std::uint8_t>& captured() const;
  [[nodiscard]] int captured_width() const;
  [[nodiscard]] int captured_height() const;
  // How often the swapchain was (re)built.
  [[nodiscard]] int swapchain_builds() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace amrvr::vk
