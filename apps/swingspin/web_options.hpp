// The browser view's command-line options, shared by `swingspin demo`,
// `readout`, `replay` and `mirror` (--web, --web-port, --web-address,
// --web-allow-remote). The view's samples are paced to the page by
// web::WebPublisher (swingspin/web/publisher.hpp).
//
// Threading: setup-time code only.
#pragma once

#include <memory>
#include <string>

#include "swingspin/core/result.hpp"
#include "swingspin/web/web_view.hpp"

namespace CLI {
class App;
}

namespace swingspin::app {

struct WebOptions {
  bool enabled = false;  ///< --web
  int port = 8765;
  std::string address = "127.0.0.1";
  bool allow_remote = false;
};

/// Registers --web, --web-port, --web-address and --web-allow-remote on
/// `sub`. Giving any of the last three implies --web.
void add_web_options(CLI::App* sub, WebOptions& options);

/// The view, started when options.enabled (else a null pointer). Errors:
/// those of web::WebView::start, with the option to change named.
Result<std::unique_ptr<web::WebView>> start_web_view(const WebOptions& options);

}  // namespace swingspin::app
