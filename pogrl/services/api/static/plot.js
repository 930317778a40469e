/* pogrl plot.js: a tiny SVG line plot, written for this dashboard (MIT, part of pogrl). No dependencies.
   const p = new PogrlPlot(element, {xLabel, yLabel, xFormat, series: [{name, color}]});
   p.update({name: [[x, y], ...]}, [{x, label}]);   // vertical marks, e.g. N_MIX */
(function () {
  "use strict";
  const NS = "http://www.w3.org/2000/svg";
  const M = { l: 56, r: 12, t: 22, b: 34 };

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

  class PogrlPlot {
    constructor(container, options) {
      this.container = container;
      this.options = Object.assign({ width: 520, height: 240, xFormat: fmt, yFormat: fmt }, options);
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
        el("text", { x: M.l - 6, y: sy(t) + 4, "text-anchor": "end" }, grid).textContent = o.yFormat(t);
      }
      for (const t of niceTicks(x0, x1, 5)) {
        el("line", { x1: sx(t), x2: sx(t), y1: M.t, y2: H - M.b }, grid);
        el("text", { x: sx(t), y: H - M.b + 16, "text-anchor": "middle" }, grid).textContent = o.xFormat(t);
      }
      el("rect", { x: M.l, y: M.t, width: W - M.l - M.r, height: H - M.t - M.b, class: "frame" }, svg);
      if (o.xLabel) el("text", { x: W - M.r, y: H - 4, "text-anchor": "end", class: "label" }, svg).textContent = o.xLabel;
      if (o.yLabel) el("text", { x: 4, y: 13, class: "label" }, svg).textContent = o.yLabel;
      for (const m of (marks || [])) {
        const g = el("g", { class: "mark" }, svg);
        el("line", { x1: sx(m.x), x2: sx(m.x), y1: M.t, y2: H - M.b }, g);
        el("text", { x: sx(m.x) + 4, y: M.t + 12 }, g).textContent = m.label;
      }
      this.points = 0;
      let lx = M.l + 16 + 6.5 * (o.yLabel || "").length - M.l * 0.8;
      for (const s of this.series) {
        const pts = (data[s.name] || []).filter(p => p[1] !== null && isFinite(p[1]));
        this.points += pts.length;
        if (pts.length) {
          el("polyline", { points: pts.map(p => `${sx(p[0]).toFixed(1)},${sy(p[1]).toFixed(1)}`).join(" "),
            stroke: s.color, class: "line", "data-series": s.name, "data-count": pts.length }, svg);
          const last = pts[pts.length - 1];
          el("circle", { cx: sx(last[0]), cy: sy(last[1]), r: 2.5, fill: s.color }, svg);
        }
        if (this.series.length > 1 || s.legend) {
          el("rect", { x: lx, y: 6, width: 10, height: 10, fill: s.color }, svg);
          const t = el("text", { x: lx + 14, y: 15, class: "legend" }, svg);
          t.textContent = s.name;
          lx += 24 + 7 * s.name.length;
        }
      }
      svg.setAttribute("data-points", this.points);
    }
  }

  window.PogrlPlot = PogrlPlot;
})();
