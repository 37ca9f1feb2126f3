// The HTML report's script (report_html.h): renders the tables and charts
// from the JSON embedded in the page. Plain browser JavaScript, no library:
// the page must work offline from one file.
"use strict";
(function () {
  const SVG = "http://www.w3.org/2000/svg";
  const errors = document.getElementById("errors");
  function reportError(message) {
    const li = document.createElement("li");
    li.textContent = message;
    errors.appendChild(li);
  }
  window.addEventListener("error", (e) => {
    reportError(`${e.message} (line ${e.lineno})`);
  });

  // Okabe & Ito (2008), "Color universal design": distinguishable with
  // every common colour-vision deficiency; the yellow is left out (too
  // light on white). Line styles cycle after the colours.
  const PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00",
                   "#56B4E9", "#000000"];
  const DASHES = ["", "6 3", "2 2", "8 3 2 3"];
  const MARKERS = ["circle", "square", "triangle", "diamond"];

  function el(tag, attrs, text) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function svg(tag, attrs, text) {
    const e = document.createElementNS(SVG, tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    return e;
  }
  const finite = (v) => typeof v === "number" && Number.isFinite(v);

  // ---- Tables: sort on a header's click, filter by a text box. ----
  function cellNumber(text) {
    const v = Number(text);
    return text.trim() !== "" && Number.isFinite(v) ? v : null;
  }
  function makeTable(t) {
    const block = el("div", { class: "table-block" });
    block.appendChild(el("h3", {}, t.title));
    const filter = el("input", { type: "search", class: "filter",
                                 placeholder: "filter rows", "aria-label": "filter rows" });
    const count = el("span", { class: "count" });
    block.appendChild(filter);
    block.appendChild(count);
    const table = el("table", { class: "sortable" });
    const head = el("tr");
    t.header.forEach((h, i) => {
      const th = el("th", { "data-column": String(i), tabindex: "0" }, h);
      th.addEventListener("click", () => sortBy(i, th));
      th.addEventListener("keydown", (e) => { if (e.key === "Enter") sortBy(i, th); });
      head.appendChild(th);
    });
    table.appendChild(el("thead")).appendChild(head);
    const body = el("tbody");
    const verdict = t.header.indexOf("verdict");
    for (const row of t.rows) {
      const tr = el("tr");
      row.forEach((c, i) => {
        const td = el("td", {}, c);
        if (cellNumber(c) !== null) td.className = "num";
        if (i === verdict) td.classList.add(c === "success" ? "ok" : c === "skipped" ? "skip" : "bad");
        tr.appendChild(td);
      });
      body.appendChild(tr);
    }
    table.appendChild(body);
    const wrap = el("div", { class: "scroll" });
    wrap.appendChild(table);
    block.appendChild(wrap);
    const rows = Array.from(body.rows);
    function update() {
      const q = filter.value.trim().toLowerCase();
      let shown = 0;
      for (const r of rows) {
        const keep = !q || r.textContent.toLowerCase().includes(q);
        r.hidden = !keep;
        shown += keep;
      }
      count.textContent = `${shown} of ${rows.length} rows`;
    }
    function sortBy(i, th) {
      const ascending = th.getAttribute("aria-sort") !== "ascending";
      for (const other of head.children) other.removeAttribute("aria-sort");
      th.setAttribute("aria-sort", ascending ? "ascending" : "descending");
      const key = (r) => r.cells[i].textContent;
      // Numbers by value, text by collation; cells without a number last.
      rows.sort((a, b) => {
        const x = cellNumber(key(a)), y = cellNumber(key(b));
        let c;
        if (x !== null && y !== null) c = x - y;
        else if (x !== null) return -1;
        else if (y !== null) return 1;
        else c = key(a).localeCompare(key(b));
        return ascending ? c : -c;
      });
      for (const r of rows) body.appendChild(r);
    }
    filter.addEventListener("input", update);
    update();
    return block;
  }

  // ---- Charts: SVG, log or linear axes, legend beside the plot. ----
  function niceStep(span) {
    const raw = span / 5, p = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [1, 2, 5, 10]) if (raw <= m * p) return m * p;
    return 10 * p;
  }
  function tickLabel(v, log) {
    if (log) return Math.abs(Math.log10(v)) >= 3 ? `1e${Math.round(Math.log10(v))}` : String(+v.toPrecision(3));
    return String(+v.toPrecision(4));
  }
  function axis(lo, hi, log, base) {
    if (log) {
      const b = base || 10, l = Math.log(lo) / Math.log(b), h = Math.log(hi) / Math.log(b);
      let a = Math.floor(l), z = Math.ceil(h);
      if (a === z) { a -= 1; z += 1; }
      const every = Math.max(1, Math.ceil((z - a) / 8));
      const ticks = [];
      for (let k = a; k <= z; k += every) ticks.push(Math.pow(b, k));
      return { lo: Math.pow(b, a), hi: Math.pow(b, z), ticks,
               map: (v) => (Math.log(v) / Math.log(b) - a) / (z - a) };
    }
    if (lo === hi) { lo -= 1; hi += 1; }
    const step = niceStep(hi - lo);
    const a = Math.floor(lo / step) * step, z = Math.ceil(hi / step) * step;
    const ticks = [];
    for (let v = a; v <= z + step / 2; v += step) ticks.push(+v.toPrecision(12));
    return { lo: a, hi: z, ticks, map: (v) => (v - a) / (z - a) };
  }
  function marker(shape, x, y, color, hollow) {
    const fill = hollow ? "white" : color, r = 3;
    const common = { fill, stroke: color, "stroke-width": "1.2" };
    if (shape === "square") return svg("rect", { x: x - r, y: y - r, width: 2 * r, height: 2 * r, ...common });
    if (shape === "triangle") return svg("polygon", { points: `${x},${y - r - 1} ${x - r - 1},${y + r} ${x + r + 1},${y + r}`, ...common });
    if (shape === "diamond") return svg("polygon", { points: `${x},${y - r - 1} ${x + r + 1},${y} ${x},${y + r + 1} ${x - r - 1},${y}`, ...common });
    return svg("circle", { cx: x, cy: y, r, ...common });
  }

  // opts: {title, xlabel, ylabel, xlog, ylog, xbase, xmin, xmax, ymin,
  // ymax, series: [{label, style, points: [[x, y(, hollow)]], line (false:
  // markers only), markers (at the points), marks (markers at other
  // points: a trajectory's knots), step}], hlines: [{y, label}], note}.
  function chart(opts) {
    const block = el("figure", { class: "chart-block" });
    const W = 560, H = 320, L = 70, R = 14, T = 12, B = 46;
    const s = svg("svg", { class: "chart", viewBox: `0 0 ${W} ${H}`, width: W, height: H, role: "img",
                           "aria-label": opts.title });
    const ok = (p) => finite(p[0]) && finite(p[1]) && (!opts.xlog || p[0] > 0) && (!opts.ylog || p[1] > 0);
    const pts = opts.series.flatMap((se) => [...se.points, ...(se.marks || [])].filter(ok));
    block.appendChild(el("figcaption", {}, opts.title));
    if (!pts.length) {
      block.appendChild(el("p", { class: "empty" }, "no data to draw (no converged run with a finite value)"));
      return block;
    }
    // Loops, not Math.min(...pts): a spread of a fine grid's points
    // exceeds the engine's argument limit.
    const extent = (i) => pts.reduce(([lo, hi], p) => [Math.min(lo, p[i]), Math.max(hi, p[i])], [Infinity, -Infinity]);
    const [xlo, xhi] = extent(0);
    let [ylo, yhi] = extent(1);
    const span = yhi - ylo || Math.abs(yhi) || 1;
    const hlines = (opts.hlines || []).filter((h) => finite(h.y) && h.y >= ylo - 0.5 * span && h.y <= yhi + 0.5 * span);
    for (const h of hlines) { ylo = Math.min(ylo, h.y); yhi = Math.max(yhi, h.y); }
    const xa = axis(opts.xmin ?? xlo, opts.xmax ?? xhi, opts.xlog, opts.xbase);
    const ya = axis(opts.ymin ?? ylo, opts.ymax ?? yhi, opts.ylog);
    const X = (v) => L + xa.map(v) * (W - L - R), Y = (v) => H - B - ya.map(v) * (H - T - B);
    const grid = svg("g", { class: "axes" });
    for (const v of xa.ticks) {
      grid.appendChild(svg("line", { x1: X(v), x2: X(v), y1: T, y2: H - B, class: "grid" }));
      grid.appendChild(svg("text", { x: X(v), y: H - B + 14, "text-anchor": "middle" }, tickLabel(v, opts.xlog)));
    }
    for (const v of ya.ticks) {
      grid.appendChild(svg("line", { x1: L, x2: W - R, y1: Y(v), y2: Y(v), class: "grid" }));
      grid.appendChild(svg("text", { x: L - 5, y: Y(v) + 4, "text-anchor": "end" }, tickLabel(v, opts.ylog)));
    }
    grid.appendChild(svg("rect", { x: L, y: T, width: W - L - R, height: H - T - B, class: "frame" }));
    grid.appendChild(svg("text", { x: (L + W - R) / 2, y: H - 8, "text-anchor": "middle", class: "label" }, opts.xlabel));
    grid.appendChild(svg("text", { x: 14, y: (T + H - B) / 2, "text-anchor": "middle", class: "label",
                                   transform: `rotate(-90 14 ${(T + H - B) / 2})` }, opts.ylabel));
    s.appendChild(grid);
    for (const h of hlines) {
      s.appendChild(svg("line", { x1: L, x2: W - R, y1: Y(h.y), y2: Y(h.y), class: "bound" }));
      s.appendChild(svg("text", { x: W - R - 4, y: Y(h.y) - 3, "text-anchor": "end", class: "bound-label" }, h.label));
    }
    const legend = el("ul", { class: "legend" });
    for (const se of opts.series) {
      const g = svg("g", { class: "series", "data-label": se.label });
      const p = se.points.filter(ok);
      if (se.line !== false && p.length > 1) {
        const d = se.step
          ? p.map((q, i) => (i ? `H${X(q[0])}V${Y(q[1])}` : `M${X(q[0])},${Y(q[1])}`)).join("")
          : p.map((q, i) => `${i ? "L" : "M"}${X(q[0])},${Y(q[1])}`).join("");
        g.appendChild(svg("path", { d, fill: "none", stroke: se.style.color, "stroke-width": se.width || 1.6,
                                    "stroke-dasharray": se.style.dash }));
      }
      if (se.markers) for (const q of p) g.appendChild(marker(se.style.marker, X(q[0]), Y(q[1]), se.style.color, q[2]));
      for (const q of (se.marks || []).filter(ok)) {
        g.appendChild(marker(se.style.marker, X(q[0]), Y(q[1]), se.style.color, false));
      }
      s.appendChild(g);
      const li = el("li");
      const sw = svg("svg", { width: 34, height: 12 });
      if (se.line !== false) sw.appendChild(svg("line", { x1: 1, x2: 33, y1: 6, y2: 6, stroke: se.style.color,
                                                          "stroke-width": 1.6, "stroke-dasharray": se.style.dash }));
      if (se.markers || se.marks) sw.appendChild(marker(se.style.marker, 17, 6, se.style.color, false));
      li.appendChild(sw);
      li.appendChild(document.createTextNode(se.label));
      legend.appendChild(li);
    }
    const row = el("div", { class: "chart-row" });
    row.appendChild(s);
    row.appendChild(legend);
    block.appendChild(row);
    if (opts.note) block.appendChild(el("p", { class: "note" }, opts.note));
    return block;
  }

  function render(data) {
    const main = document.getElementById("report");
    const methods = Array.from(new Set(data.runs.map((r) => r.method))).sort();
    const style = {};
    methods.forEach((m, i) => {
      style[m] = { color: PALETTE[i % PALETTE.length], dash: DASHES[Math.floor(i / PALETTE.length) % DASHES.length],
                   marker: MARKERS[i % MARKERS.length] };
    });
    const problems = Array.from(new Set(data.runs.map((r) => r.problem)));
    const nav = el("nav");
    const section = (id, title) => {
      const sec = el("section", { id });
      sec.appendChild(el("h2", {}, title));
      main.appendChild(sec);
      const a = el("a", { href: `#${id}` }, title);
      nav.appendChild(a);
      return sec;
    };
    main.appendChild(nav);

    const prov = section("provenance", "Provenance");
    const ul = el("ul");
    for (const line of data.preamble) ul.appendChild(el("li", {}, line));
    prov.appendChild(ul);
    prov.appendChild(el("p", {}, `${data.runs.length} runs, ${problems.length} problems, ${methods.length} methods.`));

    const isProfile = (t) => t.label.startsWith("profile-");
    const summary = section("summary", "Summary");
    for (const t of data.tables) if (!t.problem && !isProfile(t)) summary.appendChild(makeTable(t));

    const prof = section("profiles", "Performance profiles");
    prof.appendChild(el("p", {}, "Dolan and Moré (2002): the share of instances a method solves within tau times the " +
      "best method's cost. Failures never count, so a curve that ends below 1 marks them (the legend says how many)."));
    for (const [metric, label] of [["time", "solve time"], ["iterations", "iterations"]]) {
      const cost = data.profiles[metric];
      const instances = Object.values(cost);
      let xmax = 1;
      const profiled = methods.filter((m) => instances.some((c) => m in c));
      const series = profiled.map((m) => {
        const ratios = [];
        let failed = 0, tried = 0;
        for (const c of instances) {
          if (!(m in c)) continue;
          tried++;
          const best = Math.min(...Object.values(c).filter(finite));
          if (finite(c[m]) && finite(best)) ratios.push(best > 0 ? c[m] / best : 1);
          else failed++;
        }
        ratios.sort((a, b) => a - b);
        if (ratios.length) xmax = Math.max(xmax, ratios[ratios.length - 1]);
        const points = [[1, 0]];
        ratios.forEach((r, i) => points.push([r, (i + 1) / instances.length]));
        return { method: m, label: failed ? `${m} (${failed} of ${tried} failed)` : m, style: style[m], points,
                 step: true };
      });
      xmax *= 1.2;
      for (const se of series) se.points.push([xmax, se.points[se.points.length - 1][1]]);
      // More than 8 methods: one chart per transcription, on the same
      // range (ratios are to the best of all methods).
      const groups = new Map();
      for (const se of series) {
        const g = profiled.length > 8 ? se.method.split("/")[0] : "";
        if (!groups.has(g)) groups.set(g, []);
        groups.get(g).push(se);
      }
      for (const [g, list] of groups) {
        prof.appendChild(chart({ title: `Performance profile, ${label}${g ? `: ${g}` : ""} (${instances.length} instances)`,
                                 xlabel: "tau (ratio to the best method)", ylabel: "share of instances",
                                 xlog: true, xbase: 2, xmin: 1, xmax, ymin: 0, ymax: 1, series: list }));
      }
    }
    for (const t of data.tables) if (isProfile(t)) prof.appendChild(makeTable(t));

    for (const p of problems) {
      const sec = section(`problem-${problems.indexOf(p)}`, p);
      for (const t of data.tables) if (t.problem && t.title === p) sec.appendChild(makeTable(t));
      const runs = data.runs.filter((r) => r.problem === p);
      const converged = runs.filter((r) => r.status === "solved" || r.status === "acceptable");
      const failed = runs.filter((r) => r.status !== "skipped" && !converged.includes(r));
      const note = failed.length
        ? "Not converged, not drawn: " + failed.map((r) => `${r.method} N=${r.N} (${r.status})`).join("; ") + "."
        : "";
      for (const [field, label] of [["gap", "|objective gap to the reference|"], ["dense_defect", "dense defect max"]]) {
        const series = methods.filter((m) => converged.some((r) => r.method === m)).map((m) => ({
          label: m, style: style[m], markers: true,
          points: converged.filter((r) => r.method === m).sort((a, b) => a.N - b.N)
            .map((r) => [r.N, Math.abs(r[field]), !r.success]),
        }));
        // Reference slopes N^-2 and N^-4 through the coarsest point.
        const all = series.flatMap((se) => se.points).filter((q) => finite(q[1]) && q[1] > 0 && q[0] > 0);
        if (all.length > 1) {
          const n0 = Math.min(...all.map((q) => q[0])), n1 = Math.max(...all.map((q) => q[0]));
          const y0 = Math.max(...all.filter((q) => q[0] === n0).map((q) => q[1]));
          if (n1 > n0) {
            for (const [order, dash] of [[2, "1 3"], [4, "4 4"]]) {
              series.push({ label: `slope N^-${order}`, style: { color: "#888888", dash }, width: 1,
                            points: [[n0, y0], [n1, y0 * Math.pow(n0 / n1, order)]] });
            }
          }
        }
        sec.appendChild(chart({ title: `${p}: ${label} against N (hollow: converged but not a success)`,
                                xlabel: "N (intervals)", ylabel: label, xlog: true, ylog: true, series, note }));
      }
      // Trajectories: each method's best run (chosen by the report).
      const shown = runs.filter((r) => r.key in data.trajectories);
      if (shown.length) {
        const first = data.trajectories[shown[0].key];
        const names = [...(first.state_names || []), ...(first.control_names || [])];
        const bounds = first.bounds || {};
        const traj = el("div", { class: "trajectories" });
        traj.appendChild(el("h3", {}, "Trajectories (each method's best run: lines on the method's interpolant, " +
          "markers at the knots; the analytic solution dashed black where known; bounds grey)"));
        names.forEach((name, v) => {
          const isState = v < first.nx, j = isState ? v : v - first.nx;
          const series = shown.map((r) => {
            const t = data.trajectories[r.key], w = isState ? t.nx : t.nu;
            const vals = isState ? t.x : t.u, dense = isState ? t.dense_x : t.dense_u;
            return { label: `${r.method} N=${r.N}${r.success ? "" : ` (${r.verdict})`}`, style: style[r.method],
                     points: t.dense_t.map((time, k) => [time, dense[k * w + j]]),
                     marks: t.t.map((time, k) => [time, vals[k * w + j]]) };
          });
          const withAnalytic = shown.map((r) => data.trajectories[r.key]).find((t) => t.analytic_x.length);
          if (withAnalytic) {
            const w = isState ? withAnalytic.nx : withAnalytic.nu;
            const a = isState ? withAnalytic.analytic_x : withAnalytic.analytic_u;
            series.push({ label: "analytic solution", style: { color: "#000000", dash: "3 3" }, width: 1.2,
                          points: withAnalytic.dense_t.map((time, k) => [time, a[k * w + j]]) });
          }
          const lo = (isState ? bounds.x_lower : bounds.u_lower) || [], hi = (isState ? bounds.x_upper : bounds.u_upper) || [];
          const hlines = [];
          if (finite(lo[j])) hlines.push({ y: lo[j], label: "lower bound" });
          if (finite(hi[j])) hlines.push({ y: hi[j], label: "upper bound" });
          traj.appendChild(chart({ title: `${p}: ${name}`, xlabel: "t [s]", ylabel: name, series, hlines }));
        });
        sec.appendChild(traj);
      }
      // Iteration histories, one run at a time.
      const withHistory = runs.filter((r) => r.key in data.histories);
      if (withHistory.length) {
        const box = el("div", { class: "history" });
        box.appendChild(el("h3", {}, "Iteration history"));
        const select = el("select", { "aria-label": "run" });
        for (const r of withHistory) {
          select.appendChild(el("option", { value: r.key }, `${r.method} N=${r.N} seed ${r.seed}/${r.repetition}: ${r.status}`));
        }
        box.appendChild(select);
        const target = el("div", { class: "history-charts" });
        box.appendChild(target);
        const col = (name) => data.history_columns.indexOf(name);
        const draw = () => {
          target.replaceChildren();
          const h = data.histories[select.value];
          const line = (name, i) => ({ label: name, style: { color: PALETTE[i], dash: DASHES[i % DASHES.length] },
                                       points: h.map((q) => [q[col("iteration")], q[col(name)]]) });
          target.appendChild(chart({ title: "infeasibilities, barrier parameter and regularization",
            xlabel: "iteration", ylabel: "value (log scale)", ylog: true,
            series: ["primal_infeasibility", "dual_infeasibility", "mu", "regularization"].map(line) }));
          target.appendChild(chart({ title: "objective", xlabel: "iteration", ylabel: "objective",
                                     series: [line("objective", 0)] }));
        };
        select.addEventListener("change", draw);
        draw();
        sec.appendChild(box);
      }
    }
  }

  try {
    render(JSON.parse(document.getElementById("trajbench-data").textContent));
    document.body.dataset.rendered = "true";
  } catch (e) {
    reportError(String((e && e.stack) || e));
  }
})();
