#include "host/report_html.h"

#include <string>

namespace trajbench::host {

// report_assets.cpp, generated from report_html/ (core/CMakeLists.txt).
extern const char kReportScript[];
extern const char kReportStyle[];

namespace {

// Text for an HTML element's content or an attribute.
std::string HtmlEscape(const std::string& in) {
  std::string s;
  for (char c : in) {
    switch (c) {
      case '&':
        s += "&amp;";
        break;
      case '<':
        s += "&lt;";
        break;
      case '>':
        s += "&gt;";
        break;
      case '"':
        s += "&quot;";
        break;
      default:
        s += c;
    }
  }
  return s;
}

}  // namespace

std::string HtmlPage(const nlohmann::json& payload) {
  // Inside <script type="application/json"> a '<' could end the element
  // or open a comment state ("</script>", "<!--"): every '<' (only ever in
  // a JSON string) is written as the escape \u003c.
  const std::string data =
      payload.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string escaped;
  escaped.reserve(data.size());
  for (char c : data) {
    if (c == '<') {
      escaped += "\\u003c";
    } else {
      escaped += c;
    }
  }
  const std::string title =
      "trajbench report: " + payload.value("db", std::string());
  std::string s = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n";
  s += "<meta charset=\"utf-8\">\n";
  s += "<meta name=\"viewport\" content=\"width=device-width, "
       "initial-scale=1\">\n";
  s += "<title>" + HtmlEscape(title) + "</title>\n";
  s += "<style>\n" + std::string(kReportStyle) + "</style>\n";
  s += "</head>\n<body>\n";
  s += "<header><h1>" + HtmlEscape(title) + "</h1></header>\n";
  s += "<ul id=\"errors\"></ul>\n<main id=\"report\"></main>\n";
  s += "<script type=\"application/json\" id=\"trajbench-data\">" + escaped +
       "</script>\n";
  s += "<script>\n" + std::string(kReportScript) + "</script>\n";
  s += "</body>\n</html>\n";
  return s;
}

}  // namespace trajbench::host
