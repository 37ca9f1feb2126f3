// A table of a report (report.h) and its renderings: Markdown, and LaTeX
// for a paper (booktabs rules, siunitx's decimal-aligned S columns, a
// float with caption and label). Plain data; functions are pure.
#ifndef TRAJBENCH_HOST_REPORT_TABLE_H_
#define TRAJBENCH_HOST_REPORT_TABLE_H_

#include <string>
#include <vector>

namespace trajbench::host {

// Cells are text as shown (numbers already formatted); every row has
// header.size() cells.
struct Table {
  std::string title;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  // The table's key: LaTeX's \label after "tab:" and the HTML page's
  // placement (profile-*); unique in a report, empty for a problem's table
  // outside LaTeX.
  std::string label;
  // LaTeX: headers set vertically (a pivot's problem names).
  bool rotate_header = false;
  // LaTeX: a column whose value heads a group of rows (a line of its own)
  // instead of filling a column, or -1.
  int group_column = -1;
};

// "### title", then a pipe table; cells escaped (MarkdownCell).
std::string Markdown(const Table& t);

// A `table` float: caption (the title), \label{tab:<label>}, booktabs
// rules; a column whose cells are all numbers (or "-", "inf", "nan") is an
// S column aligned on the decimal point, its table-format taken from the
// cells; long text wraps in a ragged-right p column; with group_column, a
// row of its own heads each group. The document's preamble needs
// \usepackage{array,booktabs,graphicx,siunitx}.
std::string Latex(const Table& t);

// TeX's special characters escaped and line breaks as spaces, so that no
// label can inject code into a report.
std::string LatexEscape(const std::string& text);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_REPORT_TABLE_H_
