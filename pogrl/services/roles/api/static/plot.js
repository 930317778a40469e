/* pogrl plot.js: a tiny SVG line plot, written for this dashboard (MIT, part of pogrl). No dependencies.
   const p = new PogrlPlot(element, {xLabel, yLabel, xFormat, empty, series: [{name, color, label, dash}]});
   p.update({name: [[x, y], ...]}, [{x, label}]);   // vertical marks, e.g. N_MIX
   Series are drawn in the order given (the last on top); `empty` is the text shown when no series has data. */
(function () {
  "use strict";
  const NS = "http://www.w3.org/2000/svg";
  const M = { l: 56, r: 24, t: 22, b: 34 };
  const CHAR_W = 6.5;  // width of a character at the plot's font size, before the text is laid out

  function el(name, attrs, parent) {
    const node = document.createElementNS(NS, name);
    for (const k in attrs) node.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(node);
    return node;
  }

  function niceTicks(lo, hi, count) {
    if (!(hi > lo)) { hi = lo + 1; }
    const raw = (hi - lo) / Math.max(1, count);
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 2.5, 5, 10].map(m => m * mag).find(s => s >= raw) || raw;
    const ticks = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) ticks.push(+v.toPrecision(12));
    return ticks;
  }

  function fmt(v) {
    const a = Math.abs(v);
    if (a >= 1e6) return (v / 1e6).toPrecision(3) + "M";
    if (a >= 1e3) return (v / 1e3).toPrecision(3) + "k";
    if (a === 0) return "0";
    return a < 0.01 ? v.toExponential(1) : +v.toPrecision(3) + "";
  }

  function textWidth(node) {
    try {
      const w = node.getComputedTextLength();
      if (w > 0) return w;
    } catch (e) { /* not laid out yet */ }
    return CHAR_W * node.textContent.length;
  }

  /* Keep a text's box between lo and hi: move it in, keeping its anchor. */
  function clampX(node, lo, hi) {
    const w = textWidth(node), x = +node.getAttribute("x");
    const anchor = node.getAttribute("text-anchor") || "start";
    const left = anchor === "end" ? x - w : anchor === "middle" ? x - w / 2 : x;
    const shift = left < lo ? lo - left : left + w > hi ? hi - (left + w) : 0;
    if (shift) node.setAttribute("x", (x + shift).toFixed(1));
  }

  class PogrlPlot {
    constructor(container, options) {
      this.container = container;
      this.options = Object.assign({ width: 520, height: 240, xFormat: fmt, yFormat: fmt, empty: "no data" },
                                   options);
      this.series = this.options.series;
      this.points = 0;
      this.svg = el("svg", { viewBox: `0 0 ${this.options.width} ${this.options.height}`, class: "plot",
        role: "img", "aria-label": this.options.title || "" }, container);
      this.update({}, []);
    }

    update(data, marks) {
      const o = this.options, W = o.width, H = o.height, svg = this.svg;
      while (svg.firstChild) svg.removeChild(svg.firstChild);
      const all = [];
      for (const s of this.series) for (const p of (data[s.name] || [])) if (p[1] !== null && isFinite(p[1])) all.push(p);
      const xs = all.map(p => p[0]).concat((marks || []).map(m => m.x));
      const ys = all.map(p => p[1]);
      let x0 = xs.length ? Math.min(...xs) : 0, x1 = xs.length ? Math.max(...xs) : 1;
      let y0 = o.yMin !== undefined ? o.yMin : (ys.length ? Math.min(...ys) : 0);
      let y1 = o.yMax !== undefined ? o.yMax : (ys.length ? Math.max(...ys) : 1);
      if (x1 <= x0) x1 = x0 + 1;
      if (y1 <= y0) { y0 -= 0.5; y1 += 0.5; }
      const pad = (o.yMin === undefined) ? (y1 - y0) * 0.05 : 0;
      y0 -= pad; y1 += (o.yMax === undefined) ? pad : 0;
      const sx = x => M.l + (x - x0) / (x1 - x0) * (W - M.l - M.r);
      const sy = y => H - M.b - (y - y0) / (y1 - y0) * (H - M.t - M.b);
      const grid = el("g", { class: "grid" }, svg);
      for (const t of niceTicks(y0, y1, 4)) {
        el("line", { x1: M.l, x2: W - M.r, y1: sy(t), y2: sy(t) }, grid);
        el("text", { x: M.l - 6, y: sy(t) + 4, "text-anchor": "end", class: "tick y" }, grid).textContent = o.yFormat(t);
      }
      for (const t of niceTicks(x0, x1, 5)) {
        el("line", { x1: sx(t), x2: sx(t), y1: M.t, y2: H - M.b }, grid);
        const tick = el("text", { x: sx(t), y: H - M.b + 16, "text-anchor": "middle", class: "tick x" }, grid);
        tick.textContent = o.xFormat(t);
        clampX(tick, 0, W);
      }
      el("rect", { x: M.l, y: M.t, width: W - M.l - M.r, height: H - M.t - M.b, class: "frame" }, svg);
      if (o.xLabel) el("text", { x: W - M.r, y: H - 5, "text-anchor": "end", class: "label" }, svg).textContent = o.xLabel;
      if (o.yLabel) el("text", { x: 4, y: 13, class: "label" }, svg).textContent = o.yLabel;
      this.points = 0;
      const drawn = [];
      for (const s of this.series) {
        const pts = (data[s.name] || []).filter(p => p[1] !== null && isFinite(p[1]));
        this.points += pts.length;
        if (!pts.length) continue;
        drawn.push(s);
        const attrs = { points: pts.map(p => `${sx(p[0]).toFixed(1)},${sy(p[1]).toFixed(1)}`).join(" "),
          stroke: s.color, class: "line", "data-series": s.name, "data-count": pts.length };
        if (s.dash) attrs["stroke-dasharray"] = s.dash;
        if (s.width) attrs.style = "stroke-width: " + s.width;  // CSS would win over the attribute
        el("polyline", attrs, svg);
        const last = pts[pts.length - 1];
        el("circle", { cx: sx(last[0]), cy: sy(last[1]), r: 2.5, fill: s.color }, svg);
      }
      for (const m of (marks || [])) {
        const g = el("g", { class: "mark" }, svg);
        el("line", { x1: sx(m.x), x2: sx(m.x), y1: M.t, y2: H - M.b }, g);
        const label = el("text", { x: sx(m.x) + 4, y: M.t + 12 }, g);
        label.textContent = m.label;
        if (sx(m.x) + 4 + textWidth(label) > W - M.r) {  // no room right of the line: put it on the left
          label.setAttribute("x", sx(m.x) - 4);
          label.setAttribute("text-anchor", "end");
        }
        clampX(label, M.l, W - M.r);
      }
      let lx = M.l + 16 + CHAR_W * (o.yLabel || "").length - M.l * 0.8;
      if (this.series.length > 1 || this.series.some(s => s.legend)) {
        for (const s of (drawn.length ? drawn : this.series)) {  // the series this run has, once it has some
          const name = s.label || s.name;
          el("rect", { x: lx, y: 6, width: 10, height: 10, fill: s.color }, svg);
          el("text", { x: lx + 14, y: 15, class: "legend" }, svg).textContent = name;
          lx += 24 + 7 * name.length;
        }
      }
      if (!this.points) {
        el("text", { x: (M.l + W - M.r) / 2, y: (M.t + H - M.b) / 2, "text-anchor": "middle", class: "empty" },
           svg).textContent = o.empty;
      }
      svg.setAttribute("data-points", this.points);
      svg.setAttribute("data-y0", y0);
      svg.setAttribute("data-y1", y1);
    }
  }

  window.PogrlPlot = PogrlPlot;
})();
