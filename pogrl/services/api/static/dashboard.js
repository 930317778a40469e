/* The pogrl dashboard: polls the API and redraws. Reads ?refresh=<ms>; a token may follow #token=... */
(function () {
  "use strict";
  const params = new URLSearchParams(location.search);
  const refreshMs = Math.max(200, Number(params.get("refresh")) || 2000);
  const token = new URLSearchParams(location.hash.slice(1)).get("token");
  const headers = token ? { Authorization: "Bearer " + token } : {};
  const COLORS = { full: "#1f77b4", mixed: "#9467bd", partial: "#d62728", all: "#555555",
    p_partial: "#2ca02c", env: "#ff7f0e", samples: "#1f77b4", updates: "#8c564b" };

  const state = { records: [], points: [], since: 0, sinceTime: 0, refreshes: 0, errors: 0, status: null };
  window.pogrlDashboard = state;

  const returns = new PogrlPlot(document.getElementById("plot-returns"), {
    title: "return vs samples", xLabel: "samples", yLabel: "return (last 40)",
    series: [{ name: "full", color: COLORS.full }, { name: "mixed", color: COLORS.mixed },
             { name: "partial", color: COLORS.partial }, { name: "all", color: COLORS.all }] });
  const mixing = new PogrlPlot(document.getElementById("plot-mixing"), {
    title: "p_partial over time", xLabel: "time", yLabel: "p_partial", yMin: 0, yMax: 1,
    series: [{ name: "p_partial", color: COLORS.p_partial }] });
  const throughput = new PogrlPlot(document.getElementById("plot-throughput"), {
    title: "throughput", xLabel: "time", yLabel: "per second", yMin: 0,
    series: [{ name: "env steps/s", color: COLORS.env }, { name: "samples/s", color: COLORS.samples },
             { name: "updates/s", color: COLORS.updates }] });
  state.plots = { returns, mixing, throughput };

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
    const marks = s && s.n_mix ? [{ x: s.n_mix, label: "N_MIX" }] : [];
    returns.update(data, marks);
    const t0 = state.points.length ? state.points[0].time : 0;
    const span = state.points.length ? state.points[state.points.length - 1].time - t0 : 0;
    const unit = span < 120 ? 1 : span < 7200 ? 60 : 3600;
    mixing.options.xLabel = throughput.options.xLabel = { 1: "seconds", 60: "minutes", 3600: "hours" }[unit];
    const minutes = p => (p.time - t0) / unit;
    mixing.update({ p_partial: state.points.map(p => [minutes(p), p.p_partial]) }, []);
    throughput.update({
      "env steps/s": state.points.map(p => [minutes(p), p.env_steps_per_s]),
      "samples/s": state.points.map(p => [minutes(p), p.samples_per_s]),
      "updates/s": state.points.map(p => [minutes(p), p.updates_per_s]) }, []);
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
