// Checks of the HTML report in a real browser (tests/report_outputs_test.sh
// html): appended to a copy of the page after its own script, given
// EXPECT = {runs, problems} from the database, they read the DOM, click and
// type as a user would, and write one line per check ("ok: ..." or
// "FAIL: ...") into the pre element #check-results, then "check-done".
(function () {
  const out = [];
  const check = (cond, what) => out.push((cond ? "ok: " : "FAIL: ") + what);
  const visible = (table) => Array.from(table.tBodies[0].rows).filter((r) => !r.hidden);
  try {
    const errs = Array.from(document.querySelectorAll("#errors li")).map((li) => li.textContent);
    check(errs.length === 0, errs.length ? "script errors: " + errs.join(" | ") : "no script errors");
    check(document.body.dataset.rendered === "true", "the page rendered");
    const data = JSON.parse(document.getElementById("trajbench-data").textContent);
    const tables = Array.from(document.querySelectorAll("table.sortable"));
    check(tables.length === data.tables.length, `${tables.length} tables, one per report table`);
    const sections = document.querySelectorAll("section[id^='problem-']");
    check(sections.length === EXPECT.problems, `${sections.length} problem sections`);
    let rows = 0;
    for (const s of sections) rows += s.querySelector("table.sortable").tBodies[0].rows.length;
    check(rows === EXPECT.runs, `${rows} rows in the problems' tables, one per run`);

    // Sorting by a click on "objective": ascending, then descending.
    const table = sections[0].querySelector("table.sortable");
    const heads = Array.from(table.tHead.rows[0].cells);
    const col = heads.findIndex((th) => th.textContent === "objective");
    const values = () => visible(table).map((r) => Number(r.cells[col].textContent)).filter(Number.isFinite);
    heads[col].click();
    const up = values();
    check(up.length > 2 && up.every((v, i) => !i || up[i - 1] <= v), "a click sorts the objectives ascending");
    heads[col].click();
    const down = values();
    check(down.every((v, i) => !i || down[i - 1] >= v) && down[0] > down[down.length - 1],
          "a second click sorts them descending");

    // Filtering by text.
    const filter = sections[0].querySelector("input.filter");
    filter.value = "ipopt";
    filter.dispatchEvent(new Event("input"));
    const kept = visible(table);
    const all = table.tBodies[0].rows.length;
    check(kept.length > 0 && kept.length < all && kept.every((r) => r.textContent.includes("ipopt")),
          `the filter keeps ${kept.length} of ${all} rows, each with its text`);
    check(sections[0].querySelector(".count").textContent === `${kept.length} of ${all} rows`, "the count says so");
    filter.value = "";
    filter.dispatchEvent(new Event("input"));
    check(visible(table).length === all, "clearing the filter shows every row");

    // Charts: the profiles, and per problem convergence, trajectories and
    // a history, each with something drawn.
    // Expected: two profiles (one panel each with at most 8 methods), and
    // per problem two convergence plots, one per state and control, and
    // two of the history.
    let expected = 2;
    for (const s of sections) {
      const name = s.querySelector("h2").textContent;
      const run = data.runs.find((r) => r.problem === name && r.key in data.trajectories);
      const t = run ? data.trajectories[run.key] : { nx: 0, nu: 0 };
      expected += 2 + t.nx + t.nu + (data.runs.some((r) => r.problem === name && r.key in data.histories) ? 2 : 0);
    }
    const figures = Array.from(document.querySelectorAll("figure.chart-block"));
    const empty = figures.filter((f) => f.querySelector("p.empty") ||
      !f.querySelector("svg.chart g.series path, svg.chart g.series circle, svg.chart g.series rect, svg.chart g.series polygon"));
    check(figures.length === expected, `${figures.length} charts, ${expected} expected`);
    check(empty.length === 0, `every chart draws data (${empty.length} empty: ` +
          empty.map((f) => f.querySelector("figcaption").textContent).join("; ") + ")");
    const profileLegend = document.querySelector("#profiles .legend").textContent;
    check(/\d+ of \d+ failed/.test(profileLegend), "the profiles' legend names the failures");
    check(document.querySelectorAll("svg.chart line.bound").length > 0, "bounds drawn");
    check(document.querySelector("g.series[data-label='analytic solution'] path") !== null, "an analytic solution drawn");
    check(document.querySelector("g.series[data-label='slope N^-2'] path") !== null, "reference slopes drawn");
    // A trajectory's line runs on the dense interpolant: more vertices than
    // the knots marked on it.
    const traj = sections[0].querySelector(".trajectories g.series");
    const vertices = (traj.querySelector("path").getAttribute("d").match(/[ML]/g) || []).length;
    const knots = traj.querySelectorAll("circle, rect, polygon").length;
    check(knots > 2 && vertices > 2 * knots, `a trajectory: ${vertices} dense points, ${knots} knots marked`);

    // Choosing another run redraws its history.
    const select = sections[0].querySelector(".history select");
    const path = () => sections[0].querySelector(".history-charts g.series path").getAttribute("d");
    const before = path();
    select.selectedIndex = select.options.length - 1;
    select.dispatchEvent(new Event("change"));
    check(select.options.length > 1 && path() !== before, `another of ${select.options.length} runs redraws the history`);
  } catch (e) {
    out.push("FAIL: the checks threw: " + String((e && e.stack) || e));
  }
  out.push("check-done");
  const pre = document.createElement("pre");
  pre.id = "check-results";
  pre.textContent = out.join("\n");
  document.body.appendChild(pre);
})();
