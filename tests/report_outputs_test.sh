#!/usr/bin/env bash
# The publishable outputs, on one database of tests/suites/report.yaml
# (three problems, two transcriptions, three solvers, three grids; skipped
# and failed runs among them):
#
#   report_outputs_test.sh fixture BIN SRC DB   run the suite into DB
#   report_outputs_test.sh latex   BIN SRC DB   the LaTeX report compiles
#                                               with pdflatex and fits the page
#   report_outputs_test.sh html    BIN SRC DB   the HTML report in headless
#                                               Chromium: rendered, no script
#                                               error, tables sort and filter,
#                                               charts drawn
#   report_outputs_test.sh pandas  BIN SRC DB   scripts/trajbench_results.py
#                                               loads DB as the store holds it
#
# Each check also runs on a broken input and must fail there, so that none
# passes whatever the output.
set -uo pipefail
mode=$1
bin=$2
src=$3
db=$4
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
ok() { echo "ok: $*"; }
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}
q() { sqlite3 "$db" "$1"; }

case "$mode" in
fixture)
  rm -f "$db" "$db-wal" "$db-shm"
  "$bin" run "$src/tests/suites/report.yaml" --db "$db" --jobs 2 >"$tmp/run.log" 2>&1 ||
    { cat "$tmp/run.log"; fail "run"; }
  n=$(q "SELECT COUNT(*) FROM runs")
  [ "$n" = 54 ] && ok "54 runs recorded" || fail "runs: $n"
  ;;

latex)
  command -v pdflatex >/dev/null || { echo "FAIL: no pdflatex (scripts/install-deps installs it)"; exit 1; }
  # A document that \inputs a report, with the preamble the report's header
  # names. pdflatex halts on the first error; the log must not say that a
  # table is wider than the text.
  compile() { # compile BODY.tex NAME
    printf '%s\n' '\documentclass{article}' \
      "$(grep -o '\\usepackage{[^}]*}' "$1" | head -1)" \
      '\begin{document}' "\\input{$1}" '\end{document}' >"$tmp/$2.tex"
    (cd "$tmp" && pdflatex -interaction=nonstopmode -halt-on-error "$2.tex" >"$2.out" 2>&1)
  }
  "$bin" report "$db" --format latex --out "$tmp/report.tex" || fail "report --format latex"
  grep -q '\\usepackage{array,booktabs,graphicx,siunitx}' "$tmp/report.tex" &&
    ok "the report names its preamble" || fail "no \\usepackage line in the report's header"
  if compile "$tmp/report.tex" doc && [ -s "$tmp/doc.pdf" ]; then
    ok "pdflatex compiles the report"
  else
    fail "pdflatex: $(grep -A3 '^!' "$tmp/doc.log" | head -8)"
  fi
  if grep -q 'Overfull \\hbox' "$tmp/doc.log"; then
    fail "a table is wider than the text: $(grep 'Overfull \\hbox' "$tmp/doc.log" | head -3)"
  else
    ok "every table fits the text width"
  fi
  tables=$(grep -c '\\begin{table}' "$tmp/report.tex")
  captions=$(grep -c '\\caption{' "$tmp/report.tex")
  labels=$(grep -c '\\label{tab:' "$tmp/report.tex")
  [ "$tables" -ge 8 ] && [ "$tables" = "$captions" ] && [ "$tables" = "$labels" ] &&
    ok "$tables tables, each with a caption and a label" ||
    fail "tables $tables, captions $captions, labels $labels"
  for label in pivot-success pivot-time pivot-gap summary problem-cartpole profile-time; do
    grep -q "\\\\label{tab:$label}" "$tmp/report.tex" || fail "no table labelled tab:$label"
  done
  grep -q 'S\[table-format=-1.2e-2\]' "$tmp/report.tex" &&
    ok "signed gaps in a decimal-aligned siunitx column" || fail "no S column for the gaps"
  grep -q '\\toprule' "$tmp/report.tex" && grep -q '\\bottomrule' "$tmp/report.tex" && ! grep -q '\\hline' "$tmp/report.tex" &&
    ok "booktabs rules only" || fail "rules: not booktabs"
  # Every multiple-shooting cart-pole run is flagged (the solver's success on
  # a trajectory the harness measures infeasible): the legend explains (!).
  grep -q '(!): the solver claimed success' "$tmp/report.tex" && grep -q 'dynamics (!)' "$tmp/report.tex" &&
    ok "flags marked and explained" || fail "no (!) legend"
  # A hyphen is never a minus: numbers are siunitx's (a math minus), a
  # missing value an en dash.
  ! grep -qE '(^| & )-( & | \\\\)' "$tmp/report.tex" && ok "no hyphen as a missing value" || fail "a bare '-' cell"
  "$bin" report "$db" --format latex --problem cartpole --columns objective,solve_time,verdict \
    --out "$tmp/body-chosen.tex" || fail "report --columns --problem"
  if compile "$tmp/body-chosen.tex" chosen && ! grep -q brachistochrone "$tmp/body-chosen.tex"; then
    ok "chosen columns and problem compile"
  else
    fail "chosen report: $(grep -A3 '^!' "$tmp/chosen.log" | head -5)"
  fi
  # The check fails on a broken report: a table that is never closed.
  sed '0,/\\end{tabular}/{/\\end{tabular}/d}' "$tmp/report.tex" >"$tmp/body-broken.tex"
  if compile "$tmp/body-broken.tex" broken; then
    fail "a broken report compiled"
  elif grep -q '^!' "$tmp/broken.log"; then
    ok "a broken report fails to compile: $(grep -m1 '^!' "$tmp/broken.log")"
  else
    fail "a broken report failed without a TeX error: $(tail -3 "$tmp/broken.out")"
  fi
  ;;

html)
  "$bin" report "$db" --format html --out "$tmp/report.html" || fail "report --format html"
  # Self-contained: no element loads anything (scripts and styles inline).
  if grep -qiE '<(script|img|link|iframe)[^>]* (src|href)=|@import|url\(' "$tmp/report.html"; then
    fail "the page loads something: $(grep -oiE '<(script|img|link|iframe)[^>]* (src|href)=[^>]*|@import|url\([^)]*' "$tmp/report.html" | head -3)"
  else
    ok "no external resource"
  fi
  runs=$(q "SELECT COUNT(*) FROM runs")
  problems=$(q "SELECT COUNT(DISTINCT problem_label) FROM runs")
  histories=$(q "SELECT COUNT(DISTINCT run_key) FROM iterations")
  # The page with the checks appended: they run after its own script, read
  # the DOM, click and type as a user would, and write their findings into
  # the DOM that Chromium dumps (tests/report_page_checks.js).
  check_page() { # check_page IN.html OUT.html
    /usr/bin/python3 - "$1" "$src/tests/report_page_checks.js" "$2" "{runs: $runs, problems: $problems}" <<'PYEOF'
import sys
page, checks = open(sys.argv[1]).read(), open(sys.argv[2]).read()
script = f"<script>const EXPECT = {sys.argv[4]};\n{checks}</script>"
open(sys.argv[3], "w").write(page.replace("</body>", script + "</body>", 1))
PYEOF
  }
  # The findings, one per line.
  findings() { # findings DOM.html
    /usr/bin/python3 -c 'import html, re, sys
m = re.search(r"<pre id=\"check-results\">(.*?)</pre>", open(sys.argv[1]).read(), re.S)
print(html.unescape(m.group(1)) if m else "FAIL: the checks did not run")' "$1"
  }
  check_page "$tmp/report.html" "$tmp/checked.html"
  "$src/scripts/browser" dom "$tmp/checked.html" >"$tmp/dom.html" || fail "chromium"
  done_seen=0
  while IFS= read -r line; do
    case "$line" in
      ok:*) ok "${line#ok: }" ;;
      check-done) done_seen=1 ;;
      *) fail "${line#FAIL: }" ;;
    esac
  done < <(findings "$tmp/dom.html")
  [ "$done_seen" = 1 ] || fail "the checks did not finish"
  [ "$histories" -gt 0 ] || fail "no histories in the fixture"
  # The checks fail on a broken page: its data cut short (a script error).
  sed 's|"runs":\[|"runs":[}|' "$tmp/report.html" >"$tmp/broken.html"
  check_page "$tmp/broken.html" "$tmp/broken-checked.html"
  "$src/scripts/browser" dom "$tmp/broken-checked.html" >"$tmp/broken-dom.html"
  broken=$(findings "$tmp/broken-dom.html")
  grep -q '^FAIL: script errors' <<<"$broken" &&
    ok "a broken page fails the checks" || fail "a broken page passed: $(head -3 <<<"$broken")"
  # The screenshot the README shows is taken by the same command.
  "$src/scripts/browser" screenshot "$tmp/report.html" "$tmp/shot.png" 1280x900 &&
    [ "$(head -c 8 "$tmp/shot.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] &&
    ok "screenshot written (PNG)" || fail "screenshot"
  ;;

pandas)
  /usr/bin/python3 -c "import pandas" 2>/dev/null ||
    { echo "FAIL: no python3-pandas (scripts/install-deps installs it)"; exit 1; }
  "$bin" report "$db" --format csv --out "$tmp/runs.csv" || fail "report --format csv"
  /usr/bin/python3 - "$src/scripts" "$db" "$tmp/runs.csv" <<'PYEOF' || fail "the module's checks"
import json, math, sqlite3, sys
sys.path.insert(0, sys.argv[1])
import pandas as pd
import trajbench_results as tr

db, csv = sys.argv[2], sys.argv[3]
r = tr.load(db)
con = sqlite3.connect(db)
count = lambda sql: con.execute(sql).fetchone()[0]
bad = []
def check(cond, what):
    print(("ok: " if cond else "FAIL: ") + what)
    if not cond:
        bad.append(what)

check(len(r.runs) == count("SELECT COUNT(*) FROM runs"), f"runs: {len(r.runs)} rows, one per run")
check(len(r.runs.columns) == count("SELECT COUNT(*) FROM pragma_table_info('runs')"), "runs: one column per field")
check(str(r.runs["success"].dtype) == "boolean" and str(r.runs["feasible"].dtype) == "boolean", "flags as booleans")
check(r.runs["objective"].dtype == float and str(r.runs["iterations"].dtype) == "Int64", "reals as float, integers as Int64")
check(all(isinstance(p, list) for p in r.runs["plugins"]), "JSON columns parsed (plugins: lists)")
check(set(tr.successes(r.runs)["run_key"]) == {k for (k,) in con.execute("SELECT run_key FROM runs WHERE success = 1")},
      "successes() = the runs whose verdict is success")
# The same numbers as the tidy CSV report.
c = pd.read_csv(csv, float_precision="round_trip")
m = r.runs.set_index("run_key").loc[c["run_key"]]
same = all((math.isnan(a) and math.isnan(b)) or a == b for a, b in zip(m["objective"], c["objective"]))
check(same and len(c) == len(r.runs), "objectives equal the CSV report's, run for run")
check(len(r.iterations) == count("SELECT COUNT(*) FROM iterations"), f"iterations: {len(r.iterations)} rows")
knots = sum(len(json.loads(t)) * (nx + nu) for t, nx, nu in con.execute("SELECT t, nx, nu FROM trajectories"))
dense = sum(len(json.loads(t)) * (nx + nu) for t, nx, nu in con.execute("SELECT dense_t, nx, nu FROM trajectories"))
check(len(r.trajectories) == knots and knots > 0, f"trajectories: {knots} rows, one per knot and variable")
check(len(r.dense) == dense and dense > len(r.trajectories), f"dense: {dense} rows, more than the knots")
k, x0 = con.execute("SELECT run_key, json_extract(x, '$[0]') FROM trajectories LIMIT 1").fetchone()
first = r.trajectories[(r.trajectories.run_key == k) & (r.trajectories.knot == 0) & (r.trajectories.kind == "state")]
check(first["value"].iloc[0] == x0, "the first state of a trajectory as stored")
for path, error in ((db + ".missing", FileNotFoundError), (csv, ValueError)):
    try:
        tr.load(path)
        check(False, f"load('{path}') raises")
    except error as e:
        check(path in str(e), f"load of {error.__name__}: {e}")
sys.exit(1 if bad else 0)
PYEOF
  # The README's analysis runs as shown, on this database.
  sed -n '/<!-- pandas-example -->/,/<!-- \/pandas-example -->/p' "$src/README.md" |
    sed '1,/```python/d; /```/,$d' | sed "s|results/default.db|$db|" >"$tmp/example.py"
  [ "$(grep -c . "$tmp/example.py")" -ge 3 ] || fail "no pandas example in README.md"
  (cd "$src" && /usr/bin/python3 "$tmp/example.py") >"$tmp/example.out" 2>&1 &&
    grep -q 'ipopt' "$tmp/example.out" && ok "the README's example runs" ||
    fail "README example: $(cat "$tmp/example.out")"
  # The checks fail on a database that is not one.
  echo "not a database" >"$tmp/text.db"
  if /usr/bin/python3 -c "import sys; sys.path.insert(0, '$src/scripts'); import trajbench_results as tr; tr.load('$tmp/text.db')" \
    >"$tmp/text.out" 2>&1; then
    fail "a text file loaded"
  elif grep -q "'$tmp/text.db' is not a trajbench results database" "$tmp/text.out"; then
    ok "a text file refused, named"
  else
    fail "text file: $(cat "$tmp/text.out")"
  fi
  ;;
*)
  echo "usage: $0 fixture|latex|html|pandas BIN SRC DB"
  exit 2
  ;;
esac

[ "$failures" = 0 ] || { echo "$failures failed"; exit 1; }
echo "all passed"
