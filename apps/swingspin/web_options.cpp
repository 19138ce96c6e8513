#include "web_options.hpp"

#include <utility>

#include <CLI/CLI.hpp>

namespace swingspin::app {

void add_web_options(CLI::App* sub, WebOptions& options) {
  sub->add_flag("--web", options.enabled,
                "Serve the browser view (3D arm, angle plots) while it runs; open the URL it "
                "prints");
  auto implies_web = [&options](const auto&) { options.enabled = true; };
  sub->add_option("--web-port", options.port, "The browser view's port (0: any free port)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535))
      ->each(implies_web);
  sub->add_option("--web-address", options.address,
                  "Address to listen on; anything but the loopback needs --web-allow-remote")
      ->capture_default_str()
      ->each(implies_web);
  sub->add_flag_callback(
      "--web-allow-remote",
      [&options]() {
        options.allow_remote = true;
        options.enabled = true;
      },
      "Let other computers open the view (it is read-only: nothing on the network moves the "
      "rig)");
}

Result<std::unique_ptr<web::WebView>> start_web_view(const WebOptions& options) {
  if (!options.enabled) {
    return std::unique_ptr<web::WebView>();
  }
  web::WebViewOptions wo;
  wo.address = options.address;
  wo.port = options.port;
  wo.allow_remote = options.allow_remote;
  auto view = web::WebView::start(wo);
  if (!view) {
    return Error{view.error().code, "the browser view (--web-address " + options.address +
                                        " --web-port " + std::to_string(options.port) +
                                        "): " + view.error().message};
  }
  return std::move(view).value();
}

}  // namespace swingspin::app
