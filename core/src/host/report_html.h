// The HTML report (`trajbench report --format html`): one self-contained
// page, its script and style sheet inlined (report_html/report.js and
// report.css, compiled into the binary), that needs no network to view.
// The script renders, from the data embedded in the page: the report's
// tables (sortable by a click on a header, filtered by a text box), the
// performance profiles, per problem the convergence against N and the
// trajectories (each method's best run on its dense interpolant, the knots
// marked, the analytic solution and the bounds where the problem has
// them), each run's iteration history (chosen from a list), and the
// provenance. Charts are SVG drawn by the script, in the Okabe-Ito
// colour-blind palette with line styles, legends beside the plots.
//
// When the page has rendered, <body> carries data-rendered="true"; script
// errors are listed in #errors (the browser test reads both).
#ifndef TRAJBENCH_HOST_REPORT_HTML_H_
#define TRAJBENCH_HOST_REPORT_HTML_H_

#include <nlohmann/json.hpp>
#include <string>

namespace trajbench::host {

// The page for a payload: {db, preamble, tables, runs, profiles,
// history_columns, histories, trajectories} as report.cpp's PagePayload
// builds it. The payload is embedded as JSON, every "<" escaped, so that no
// label can end the script element.
std::string HtmlPage(const nlohmann::json& payload);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_REPORT_HTML_H_
