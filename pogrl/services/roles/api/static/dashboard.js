/* The pogrl dashboard: polls the API and redraws. Reads ?refresh=<ms>; a token may follow #token=... */
(function () {
  "use strict";
  const params = new URLSearchParams(location.search);
  const refreshMs = Math.max(200, Number(params.get("refresh")) || 2000);
  const token = new URLSearchParams(location.hash.slice(1)).get("token");
  const headers = token ? { Authorization: "Bearer " + token } : {};
  const COLORS = { full: "#1f77b4", mixed: "#9467bd", partial: "#d62728", all: "#9a9a9a",
    p_partial: "#2ca02c", env: "#ff7f0e", samples: "#1f77b4", updates: "#8c564b" };
  /* The learner's diagnostics, by panel: each algorithm writes some of these names (the others stay empty). */
  const LEARNER_PANELS = {
    loss: { title: "policy loss vs samples", yLabel: "loss", series: [
      { name: "loss/policy", label: "policy", color: "#1f77b4" },
      { name: "loss/surrogate", label: "surrogate", color: "#9467bd" },
      { name: "loss/actor", label: "actor", color: "#d62728" }] },
    entropy: { title: "entropy vs samples", yLabel: "entropy", series: [
      { name: "policy/entropy", label: "policy", color: "#2ca02c" },
      { name: "sac/entropy", label: "sac", color: "#17becf" },
      { name: "policy/entropy_bound", label: "bound", color: "#555555", dash: "5 3" }] },
    kl: { title: "KL vs samples", yLabel: "KL", series: [{ name: "policy/kl", label: "KL", color: "#e377c2" }] },
    value: { title: "value fit vs samples", yLabel: "value loss", series: [
      { name: "loss/value", label: "value", color: "#8c564b" },
      { name: "loss/critic", label: "critic", color: "#bcbd22" }] },
    staleness: { title: "policy lag of trained samples vs samples", yLabel: "updates", series: [
      { name: "lag/updates_mean", label: "mean", color: "#7f7f7f" },
      { name: "lag/updates_max", label: "max", color: "#d62728", dash: "5 3" }] },
  };

  const state = { records: [], points: [], since: 0, sinceTime: 0, refreshes: 0, errors: 0, status: null };
  window.pogrlDashboard = state;

  /* "all" first, dashed and thin, so the view curves (mixed last, on top) stay visible where they coincide. */
  const returns = new PogrlPlot(document.getElementById("plot-returns"), {
    title: "return vs samples", xLabel: "samples", yLabel: "return (last 40)", empty: "no return yet",
    series: [{ name: "all", color: COLORS.all, dash: "6 4", width: 1.5 }, { name: "full", color: COLORS.full },
             { name: "partial", color: COLORS.partial }, { name: "mixed", color: COLORS.mixed }] });
  const mixing = new PogrlPlot(document.getElementById("plot-mixing"), {
    title: "p_partial over time", xLabel: "time", yLabel: "p_partial", yMin: 0, yMax: 1,
    series: [{ name: "p_partial", color: COLORS.p_partial }] });
  const throughput = new PogrlPlot(document.getElementById("plot-throughput"), {
    title: "throughput", xLabel: "time", yLabel: "per second", yMin: 0,
    series: [{ name: "env steps/s", color: COLORS.env },
             { name: "samples/s", color: COLORS.samples, dash: "6 4" }] });  // dashed: both show where equal
  const updates = new PogrlPlot(document.getElementById("plot-updates"), {
    title: "updates per second", xLabel: "time", yLabel: "updates/s", yMin: 0,
    series: [{ name: "updates/s", color: COLORS.updates }] });
  const learner = {};
  for (const [id, panel] of Object.entries(LEARNER_PANELS)) {
    learner[id] = new PogrlPlot(document.getElementById("plot-" + id), {
      title: panel.title, xLabel: "samples", yLabel: panel.yLabel, series: panel.series,
      empty: "no " + panel.series.map(s => s.name).join(", ") + " in this run's records" });
  }
  state.plots = Object.assign({ returns, mixing, throughput, updates }, learner);

  async function get(path) {
    const response = await fetch(path, { headers, cache: "no-store" });
    if (!response.ok) throw new Error(path + ": HTTP " + response.status);
    return response.json();
  }

  function text(id, value) { document.getElementById(id).textContent = value; }
  function num(v, digits) { return v === null || v === undefined ? "–" : Number(v).toFixed(digits); }

  function renderStatus(s) {
    text("run", `${s.run_id} · ${s.task} · ${s.algo} · obs ${s.obs}`);
    text("phase", s.paused ? s.phase + " (paused)" : s.phase);
    text("samples", `${s.global_samples.toLocaleString()} / ${s.target_samples.toLocaleString()}`);
    text("iteration", `${s.iteration} (policy v${s.policy_version})`);
    text("p_partial", num(s.p_partial, 3));
    text("return", num(s.return_last40, 2));
    const bv = s.return_last40_by_view;
    text("return_by_view", `${num(bv.full, 1)} / ${num(bv.mixed, 1)} / ${num(bv.partial, 1)}`);
    text("rates", `${num(s.env_steps_per_s, 0)} steps/s · ${num(s.updates_per_s, 2)} updates/s`);
    const rejected = Object.entries(s.rejected).map(([k, v]) => `${k}: ${v}`).join(", ") || "none";
    const dropped = Object.entries(s.dropped).map(([k, v]) => `${k}: ${v}`).join(", ") || "none";
    text("problems", `rejected ${rejected} · dropped ${dropped} · duplicates ${s.duplicates}`);
    const body = document.querySelector("#actors tbody");
    body.replaceChildren(...s.actors.map(a => {
      const row = document.createElement("tr");
      row.className = a.alive ? "alive" : "dead";
      const seen = a.last_seen ? Math.max(0, s.time - a.last_seen).toFixed(1) + " s ago" : "–";
      for (const v of [a.id, a.host, a.pid, a.alive ? "yes" : "no", seen, a.policy_version, a.policy_lag,
                       a.steps.toLocaleString(), num(a.steps_per_s, 0), a.restarts]) {
        const cell = document.createElement("td");
        cell.textContent = v;
        row.appendChild(cell);
      }
      return row;
    }));
    text("actors-count", `${s.actors.filter(a => a.alive).length} alive of ${s.actors.length}`);
  }

  function bySamples(name) {
    const points = [];
    for (const r of state.records) {
      const x = r.global_samples, y = r[name];
      if (x !== undefined && x !== null && y !== undefined && y !== null) points.push([x, y]);
    }
    return points;
  }

  function redraw() {
    const s = state.status;
    const data = { full: [], mixed: [], partial: [], all: [] };
    for (const r of state.records) {
      const x = r.global_samples;
      if (x === undefined || x === null) continue;
      for (const view of ["full", "mixed", "partial"]) {
        const y = r["return_last40/" + view];
        if (y !== undefined && y !== null) data[view].push([x, y]);
      }
      if (r.return_last40 !== undefined && r.return_last40 !== null) data.all.push([x, r.return_last40]);
    }
    const lagged = state.records.filter(r => r["lag/updates_mean"] !== undefined && r["lag/updates_mean"] !== null);
    const lag = lagged.length ? lagged[lagged.length - 1] : {};
    text("staleness", `${num(lag["lag/updates_mean"], 0)} / ${num(lag["lag/updates_max"], 0)} updates`);
    const marks = s && s.n_mix ? [{ x: s.n_mix, label: "N_MIX" }] : [];
    returns.update(data, marks);
    for (const [id, panel] of Object.entries(LEARNER_PANELS)) {
      const series = {};
      for (const { name } of panel.series) series[name] = bySamples(name);
      learner[id].update(series, []);
    }
    const t0 = state.points.length ? state.points[0].time : 0;
    const span = state.points.length ? state.points[state.points.length - 1].time - t0 : 0;
    const unit = span < 120 ? 1 : span < 7200 ? 60 : 3600;
    mixing.options.xLabel = throughput.options.xLabel = { 1: "seconds", 60: "minutes", 3600: "hours" }[unit];
    const minutes = p => (p.time - t0) / unit;
    mixing.update({ p_partial: state.points.map(p => [minutes(p), p.p_partial]) }, []);
    throughput.update({
      "env steps/s": state.points.map(p => [minutes(p), p.env_steps_per_s]),
      "samples/s": state.points.map(p => [minutes(p), p.samples_per_s]) }, []);
    updates.options.xLabel = throughput.options.xLabel;
    updates.update({ "updates/s": state.points.map(p => [minutes(p), p.updates_per_s]) }, []);
  }

  async function refresh() {
    try {
      const [status, metrics, timeline] = await Promise.all([
        get("api/v1/status"), get("api/v1/metrics?since=" + state.since),
        get("api/v1/timeline?since=" + state.sinceTime)]);
      state.status = status;
      state.records.push(...metrics.records);
      state.since = metrics.last_iteration;
      state.points.push(...timeline.points);
      state.sinceTime = timeline.last_time;
      renderStatus(status);
      redraw();
      state.refreshes += 1;
      text("updated", "updated " + new Date().toLocaleTimeString());
      document.body.classList.remove("stale");
    } catch (error) {
      state.errors += 1;
      text("updated", "no answer: " + error.message);
      document.body.classList.add("stale");
    } finally {
      setTimeout(refresh, refreshMs);
    }
  }
  refresh();
})();
