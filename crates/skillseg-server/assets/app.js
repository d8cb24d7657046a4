// The live page of `skillseg serve`: draws the session pushed by the server (server-sent
// events) and sends corrections. No framework; everything is redrawn at most once per frame,
// and the plots draw at most one point per pixel column, so 1 kHz input stays smooth.
"use strict";

const $ = (id) => document.getElementById(id);
const GRIPPER_EVENTS = { pick: "close", close_gripper: "close", place: "open", open_gripper: "open" };
let colors = {};
let skills = [];
let session = null; // the SessionView of the server, kept up to date by the pushes
let events = null;
let selected = null; // position of the selected program segment
let cursorTime = null; // time picked on the plots, where "split" cuts
let representation = "skills";
let timelineSource = "segmentation";
let douglasPeucker = null; // the last time-line fetched from the server: { take, accepted, at, data }
let douglasPeuckerLoading = false;
let drawPending = false;
let models = []; // the base model and the models directory's, with their lineage
let exchangeable = []; // the skills that can stand in for each other
let executing = false; // a run on the simulated robot was asked for and has not answered
let executeError = null; // why the last run could not start or failed

async function api(path, options = {}) {
  const response = await fetch(path, options);
  const text = await response.text();
  const body = text ? JSON.parse(text) : null;
  if (response.status === 401) showLogin();
  if (!response.ok) throw new Error((body && body.error) || response.statusText);
  return body;
}

// Without the token's cookie the API answers 401: say how to get in. The server sends a right
// `?token=` on to the page without it, so a token still in the address is a wrong one.
function showLogin() {
  document.body.classList.add("locked");
  $("login").hidden = false;
  $("login-reason").textContent = new URLSearchParams(location.search).has("token")
    ? "The token in this address is not this server's: it draws a new one at every start, unless started with --token-file."
    : "";
}

$("login-form").onsubmit = (event) => {
  event.preventDefault();
  location.href = `/?token=${encodeURIComponent($("login-token").value.trim())}${location.hash}`;
};

function showError(err) {
  const box = $("error");
  box.hidden = !err;
  box.textContent = err ? String(err.message || err) : "";
}

function jsonPost(path, body) {
  return api(path, {
    method: "POST",
    headers: { "content-type": "application/json" },
    body: JSON.stringify(body || {}),
  });
}

// ---- sessions ----------------------------------------------------------------------------

async function refreshSessionList(current) {
  const list = await api("/api/sessions");
  const select = $("sessions");
  select.replaceChildren(
    ...list.map((s) => {
      const option = document.createElement("option");
      option.value = s.id;
      option.textContent = `${s.name} (${s.segments} skills${s.recording ? ", recording" : ""})`;
      return option;
    }),
  );
  if (current) select.value = current;
  return list;
}

async function openSession(id) {
  if (events) events.close();
  session = null;
  selected = null;
  executeError = null;
  cursorTime = null;
  location.hash = id;
  $("export").href = `/api/sessions/${id}/program.json`;
  await refreshSessionList(id);
  events = new EventSource(`/api/sessions/${id}/events`);
  events.onmessage = (message) => receive(JSON.parse(message.data));
}

async function newSession() {
  const model = $("new-model").value;
  const created = await jsonPost("/api/sessions", model ? { model } : {});
  await openSession(created.id);
  return created.id;
}

async function start() {
  const info = await api("/api/info");
  skills = info.skills.map((s) => s.name);
  info.skills.forEach((s) => (colors[s.name] = s.color));
  exchangeable = info.exchangeable;
  await refreshModels();
  const wanted = location.hash.slice(1);
  const list = await refreshSessionList();
  if (wanted && list.some((s) => s.id === wanted)) await openSession(wanted);
  else if (list.length) await openSession(list[0].id);
  else await newSession();
}

// ---- models ------------------------------------------------------------------------------

async function refreshModels() {
  models = (await api("/api/models")).models;
  for (const id of ["new-model", "model-choice"]) {
    const select = $(id);
    const kept = select.value;
    select.replaceChildren(
      ...models.map((m) => {
        const option = document.createElement("option");
        option.value = m.name;
        option.textContent = m.base ? `base (${m.trained_on.split(";")[0]})` : m.name;
        return option;
      }),
    );
    if (models.some((m) => m.name === kept)) select.value = kept;
  }
  scheduleDraw();
}

/// One line of a model's history: what it was adapted from, with what, and the held-out check.
function lineageText(model) {
  const adaptations = model.lineage.adaptations || [];
  if (!adaptations.length) return model.base ? `(${model.trained_on})` : "";
  const steps = adaptations.map((a) => {
    const demos = a.demonstrations.map((d) => `${d.file} (${d.samples} samples)`).join(", ");
    const check = a.held_out ? `, held-out C ${a.held_out.before.toFixed(4)} → ${a.held_out.after.toFixed(4)}` : "";
    return `from ${a.base.name} with ${demos} on ${a.created}${check}`;
  });
  return `(adapted ${steps.join("; then ")})`;
}

function drawModel() {
  const name = session ? session.model : null;
  $("model-name").textContent = name || "–";
  const model = models.find((m) => m.name === name);
  $("model-lineage").textContent = model ? lineageText(model) : "";
  const adapt = session && session.adapt;
  const running = Boolean(adapt && adapt.running);
  $("adapt").disabled = !session || running || session.live_take != null;
  $("switch-model").disabled = !session || running || session.live_take != null;
  const status = $("adapt-status");
  status.classList.toggle("harmful", Boolean(adapt && adapt.harmful));
  status.textContent = adapt ? adaptText(adapt) : "";
  const notice = $("notice");
  notice.hidden = !(session && session.notice);
  notice.textContent = (session && session.notice) || "";
}

function adaptText(adapt) {
  if (adapt.running) {
    const steps = adapt.total ? ` ${adapt.done}/${adapt.total}` : "";
    return `adapting ${adapt.base} from ${adapt.corrections} corrections (${adapt.demonstrations} labelled stretches): ${adapt.stage}${steps}…`;
  }
  if (adapt.error) return `adapting failed: ${adapt.error}`;
  let text = `adapted ${adapt.base} into ${adapt.model}`;
  if (adapt.check) {
    const c = adapt.check;
    text += `; held-out C (${c.held_out}, ${c.files} recordings): before ${c.before.toFixed(4)}, after ${c.after.toFixed(4)}`;
    if (adapt.harmful) text += ` — warning: C dropped by more than 0.01, the adaptation may break what worked; check the corrections or switch back`;
  } else if (adapt.unchecked) {
    text += `; not checked on held-out data: ${adapt.unchecked}`;
  }
  return text;
}

// ---- pushes ------------------------------------------------------------------------------

function receive(message) {
  const hadScene = Boolean(session && session.simulated_scene);
  receiveInto(message);
  // A recording with a scene answers why the last run could not start.
  if (session && session.simulated_scene && !hadScene) executeError = null;
  scheduleDraw();
}

function receiveInto(message) {
  if (message.type === "state") {
    session = message.state;
  } else if (!session) {
    return; // the full state always comes first; anything before it is stale
  } else if (message.type === "live") {
    const take = session.takes[message.take] || (session.takes[message.take] = { points: [] });
    const last = take.points.length ? take.points[take.points.length - 1][0] : -Infinity;
    // Points may repeat across the first snapshot and the first update: keep them once.
    for (const point of message.points) if (point[0] > last) take.points.push(point);
    const ended = message.finished && !take.finished;
    Object.assign(take, {
      source: message.source,
      task: message.task,
      accepted: message.accepted,
      rejected: message.rejected,
      last_rejection: message.last_rejection,
      finished: message.finished,
    });
    Object.assign(session, message.state);
    if (ended) refreshSessionList(session.id).catch(showError);
  } else if (message.type === "program") {
    Object.assign(session, message.state);
  } else if (message.type === "execution") {
    session.execution = message.execution;
  } else if (message.type === "adapt") {
    const finished = session.adapt && session.adapt.running && !message.adapt.running;
    session.adapt = message.adapt;
    if (finished) refreshModels().catch(showError);
  }
}

function scheduleDraw() {
  if (drawPending) return;
  drawPending = true;
  requestAnimationFrame(() => {
    drawPending = false;
    draw();
  });
}

// ---- drawing -----------------------------------------------------------------------------

/// The take shown in the timeline and plots: the one being recorded, else the main one.
function shownTake() {
  if (!session || !session.takes.length) return null;
  // A new take is announced before its first samples arrive: show the main one until then.
  const index = session.takes[session.live_take] ? session.live_take : 0;
  return { index, take: session.takes[index] };
}

function timeRange(shown) {
  const points = shown ? shown.take.points : [];
  const segments = shown && shown.take.task ? shown.take.task.segments : [];
  const start = points.length ? points[0][0] : segments.length ? segments[0].start : 0;
  let end = points.length ? points[points.length - 1][0] : start;
  if (segments.length) end = Math.max(end, segments[segments.length - 1].end);
  return [start, Math.max(end, start + 10)];
}

/// The segments drawn on the timeline: the edited program of the shown take, so corrections
/// show at once; a replacement being recorded shows its own recognition.
function timelineSegments(shown) {
  if (!shown) return [];
  if (shown.index !== 0) return shown.take.task.segments.map((s) => ({ ...s, position: null }));
  return session.program
    .map((entry, position) => ({ ...entry, position }))
    .filter((entry) => entry.take === 0);
}

function draw() {
  drawStatus();
  const shown = shownTake();
  const range = timeRange(shown);
  drawTimeline(shown, range);
  drawPlots($("plots"), shown ? shown.take.points : [], timelineSegments(shown), range, cursorTime);
  drawProgram();
  drawSegmentPanel();
  drawExecution();
  drawModel();
}

function drawStatus() {
  const take = session && session.takes[session.live_take ?? session.takes.length - 1];
  let text = "no recording yet: start the simulated demonstration, replay a file or connect a robot driver";
  if (take) {
    const state = session.live_take != null ? "recording" : "finished";
    text = `${take.source}: ${state}, ${take.accepted} samples`;
    if (take.rejected) text += `, ${take.rejected} rejected (last: ${take.last_rejection})`;
  }
  $("status").textContent = text;
  $("undo").disabled = !session || !session.can_undo;
  $("redo").disabled = !session || !session.can_redo;
  const pending = $("pending");
  pending.hidden = !session || session.pending_replace == null;
  if (!pending.hidden) {
    pending.textContent = `skill ${session.pending_replace + 1} will be replaced by the next recording `;
    const cancel = document.createElement("button");
    cancel.textContent = "cancel";
    cancel.onclick = () => edit({ op: "cancel_replace" });
    pending.append(cancel);
  }
}

function svg(tag, attributes, text) {
  const element = document.createElementNS("http://www.w3.org/2000/svg", tag);
  for (const [key, value] of Object.entries(attributes)) element.setAttribute(key, value);
  if (text != null) element.textContent = text;
  return element;
}

function drawTimeline(shown, [t0, t1]) {
  const box = $("timeline");
  const width = box.clientWidth || 800;
  const height = box.clientHeight || 70;
  const x = (t) => ((t - t0) / (t1 - t0)) * width;
  const children = [];
  const segments = timelineSegments(shown);
  if (representation === "skills") {
    for (const s of segments) {
      const left = x(s.start);
      const w = Math.max(1, x(s.end) - left);
      const group = svg("g", {});
      const block = svg("rect", {
        x: left, y: 4, width: w, height: height - 22,
        class: `block ${s.stage}${s.position != null && s.position === selected ? " selected" : ""}`,
        "data-stage": s.stage, "data-label": s.label,
      });
      block.append(svg("title", {}, `${s.label} ${s.start.toFixed(2)}-${s.end.toFixed(2)} s (${s.stage})`));
      if (s.position != null) block.onclick = () => select(s.position);
      group.append(block);
      // The skill's own colour under the stage colour, so both read at a glance.
      group.append(svg("rect", { x: left, y: height - 16, width: w, height: 10, fill: colors[s.label] || "#444" }));
      if (w > 30) group.append(svg("text", { x: left + 3, y: 22 }, s.label.replace(/_/g, " ")));
      children.push(group);
    }
    // Parts of the recording the teacher deleted or replaced: outlined, so the gap is explained.
    if (shown && shown.index === 0 && shown.take.task) {
      for (const s of shown.take.task.segments) {
        const middle = (s.start + s.end) / 2;
        if (segments.some((d) => d.start <= middle && middle < d.end)) continue;
        const left = x(s.start);
        const w = Math.max(1, x(s.end) - left);
        children.push(svg("rect", { x: left + 1, y: 5, width: w - 2, height: height - 12, class: "removed" }));
        if (w > 40) children.push(svg("text", { x: left + 3, y: 22 }, "removed"));
      }
    }
  } else {
    // The time-line representation of [51]: unlabelled points where the segmentation cuts,
    // and gripper events; no skills.
    children.push(svg("line", { x1: 0, x2: width, y1: height / 2, y2: height / 2, stroke: "#999" }));
    for (const point of timelineEntries(shown)) {
      const cx = x(point.time);
      if (point.gripper === "moving") {
        // Fingers starting to move: marked, unlabelled, so the open/close labels stay legible.
        children.push(svg("rect", { x: cx - 2, y: height / 2 - 10, width: 4, height: 20, class: "gripper-event", fill: "#999" }));
      } else if (point.gripper) {
        children.push(svg("rect", { x: cx - 6, y: height / 2 - 14, width: 12, height: 28, class: "gripper-event", fill: "#555" }));
        children.push(svg("text", { x: cx + 8, y: 14 }, `${point.gripper} gripper`));
      } else {
        children.push(svg("circle", { cx, cy: height / 2, r: 5, class: "waypoint", fill: "#fff", stroke: "#333", "stroke-width": 2 }));
      }
    }
  }
  if (cursorTime != null) {
    children.push(svg("line", { x1: x(cursorTime), x2: x(cursorTime), y1: 0, y2: height, stroke: "#c33" }));
  }
  box.setAttribute("viewBox", `0 0 ${width} ${height}`);
  box.replaceChildren(...children);
}

/// The entries of the time-line representation of the shown take, from the chosen source.
function timelineEntries(shown) {
  if (timelineSource === "segmentation") return segmentationTimeline(timelineSegments(shown));
  return douglasPeuckerTimeline(shown);
}

/// The time-line of [51] as the server computes it (Douglas-Peucker points of the trajectory
/// and gripper state changes); refetched at most once a second while the take grows.
function douglasPeuckerTimeline(shown) {
  if (!shown) return [];
  const accepted = shown.take.accepted;
  const cached = douglasPeucker && douglasPeucker.take === shown.index ? douglasPeucker : null;
  if (!(cached && cached.accepted === accepted) && !douglasPeuckerLoading) {
    if (cached && Date.now() - cached.at < 1000) {
      setTimeout(scheduleDraw, 1000);
    } else {
      douglasPeuckerLoading = true;
      api(`/api/sessions/${session.id}/timeline?take=${shown.index}`)
        .then((data) => (douglasPeucker = { take: shown.index, accepted, at: Date.now(), data }))
        .catch(showError)
        .finally(() => {
          douglasPeuckerLoading = false;
          scheduleDraw();
        });
    }
  }
  if (!cached) return [];
  const change = { holding: "close", no_object: "open", moving: "moving" }; // the state changed to
  return [
    ...cached.data.points.map((p) => ({ time: p.time, position: p.position })),
    ...cached.data.gripper_events.map((p) => ({ time: p.time, position: p.position, gripper: change[p.gripper] })),
  ].sort((a, b) => a.time - b.time);
}

/// The time-line representation built from our segmentation points, as the paper did (§4.4):
/// a waypoint at every segmentation point and at both ends, a gripper event per gripper skill.
function segmentationTimeline(segments) {
  const points = [];
  segments.forEach((s, i) => {
    const gripper = GRIPPER_EVENTS[s.label];
    if (gripper) points.push({ time: (s.start + s.end) / 2, gripper, position: s.parameters.start_position });
    else points.push({ time: s.start, position: s.parameters.start_position });
    if (i === segments.length - 1) points.push({ time: s.end, position: s.parameters.end_position });
  });
  return points;
}

/// Position z, force z and |f| of `points` over [t0, t1], on coloured bands of `bands`' skills.
function drawPlots(canvas, points, bands, [t0, t1], cursor) {
  const ratio = window.devicePixelRatio || 1;
  const width = canvas.clientWidth || 800;
  const height = canvas.clientHeight || 300;
  canvas.width = width * ratio;
  canvas.height = height * ratio;
  const g = canvas.getContext("2d");
  g.scale(ratio, ratio);
  g.clearRect(0, 0, width, height);
  const x = (t) => ((t - t0) / (t1 - t0)) * width;
  const panels = [
    { top: 0, height: height * 0.45, series: [[1, "#1f4e79", "position z [m]"]] },
    { top: height * 0.5, height: height * 0.5, series: [[2, "#c0392b", "force z [N]"], [3, "#555", "|f| [N]"]] },
  ];
  for (const panel of panels) {
    for (const s of bands) {
      g.fillStyle = colors[s.label] || "#444";
      g.globalAlpha = 0.25;
      g.fillRect(x(s.start), panel.top, Math.max(1, x(s.end) - x(s.start)), panel.height);
    }
    g.globalAlpha = 1;
    let low = Infinity;
    let high = -Infinity;
    for (const p of points) for (const [k] of panel.series) { low = Math.min(low, p[k]); high = Math.max(high, p[k]); }
    if (!(high > low)) { low -= 1; high += 1; }
    const pad = (high - low) * 0.08;
    const y = (v) => panel.top + panel.height - ((v - low + pad) / (high - low + 2 * pad)) * panel.height;
    panel.series.forEach(([k, color, label], i) => {
      g.strokeStyle = color;
      g.lineWidth = 1.2;
      g.beginPath();
      let column = null;
      for (const p of points) {
        const px = Math.round(x(p[0]));
        if (px === column) continue; // one point per pixel column is all that can show
        if (column === null) g.moveTo(px, y(p[k]));
        else g.lineTo(px, y(p[k]));
        column = px;
      }
      g.stroke();
      g.fillStyle = color;
      g.font = "11px system-ui, sans-serif";
      g.fillText(label, 6 + i * 90, panel.top + 12);
    });
    g.fillStyle = "#777";
    g.fillText(high.toFixed(panel.series[0][0] === 1 ? 3 : 1), width - 50, panel.top + 12);
    g.fillText(low.toFixed(panel.series[0][0] === 1 ? 3 : 1), width - 50, panel.top + panel.height - 4);
  }
  g.fillStyle = "#777";
  g.fillText(`${t0.toFixed(1)} s`, 4, height - 4);
  g.fillText(`${t1.toFixed(1)} s`, width - 40, height - 16);
  if (cursor != null) {
    g.strokeStyle = "#c33";
    g.beginPath();
    g.moveTo(x(cursor), 0);
    g.lineTo(x(cursor), height);
    g.stroke();
  }
}

function cell(row, text, className) {
  const td = document.createElement("td");
  if (className) td.className = className;
  if (text instanceof Node) td.append(text);
  else td.textContent = text;
  row.append(td);
  return td;
}

function button(label, title, action) {
  const b = document.createElement("button");
  b.textContent = label;
  b.title = title;
  b.className = label.replace(/\W+/g, "-");
  b.onclick = (event) => {
    event.stopPropagation();
    action();
  };
  return b;
}

function drawProgram() {
  const table = $("program");
  const program = session ? session.program : [];
  if (representation === "timeline") return drawTimelineList(table);
  const uncertain = program.filter((entry) => entry.uncertain).length;
  $("program-title").textContent = `task program: ${program.length} skills` +
    (uncertain ? ` (${uncertain} uncertain: please confirm or relabel)` : "");
  table.tHead.innerHTML =
    "<tr><th>#</th><th>skill</th><th>time [s]</th><th>duration [s]</th><th>peak |f| [N]</th><th>mean |f| [N]</th><th>path [mm]</th><th>stage</th><th></th></tr>";
  const body = table.tBodies[0];
  if (body.dataset.view !== "skills") body.replaceChildren();
  body.dataset.view = "skills";
  program.forEach((entry, position) => {
    const next = program[position + 1];
    const canMerge = entry.editable && next && next.editable && next.take === entry.take;
    // Rows are rebuilt only when they change, so a relabel menu open during a recording stays.
    const edited = entry.editable_parameters.some((p) => p.original != null);
    const key = JSON.stringify([entry.label, entry.stage, entry.start, entry.end, entry.take, entry.editable,
      canMerge, position === selected, position === session.pending_replace, entry.uncertain, entry.demonstrated, edited]);
    const existing = body.rows[position];
    if (existing && existing.dataset.key === key) return;
    const row = document.createElement("tr");
    row.dataset.key = key;
    row.className = "segment";
    row.dataset.position = position;
    row.dataset.label = entry.label;
    row.dataset.stage = entry.stage;
    if (position === selected) row.classList.add("selected");
    if (position === session.pending_replace) row.classList.add("pending");
    if (edited) {
      row.classList.add("edited");
      row.title = "parameters changed: select it to see them";
    }
    // Beyond what the model was trained on: the label is a guess the teacher should check.
    if (entry.uncertain) {
      row.classList.add("uncertain");
      row.title = `uncertain: novelty ${entry.novelty.toFixed(1)} (above 1 is unlike the training data)`;
    }
    row.onclick = () => select(position);
    const p = entry.parameters;
    cell(row, String(position + 1));
    const label = document.createElement("select");
    label.className = "relabel";
    label.disabled = !entry.editable;
    for (const name of skills) {
      const option = document.createElement("option");
      option.value = option.textContent = name;
      label.append(option);
    }
    label.value = entry.label;
    label.onclick = (event) => event.stopPropagation();
    label.onchange = () => edit({ op: "relabel", position, label: label.value });
    const swatch = document.createElement("span");
    swatch.className = "swatch";
    swatch.style.background = colors[entry.label];
    const labelCell = cell(row, swatch);
    labelCell.append(label);
    if (entry.demonstrated !== entry.label) {
      const exchanged = document.createElement("span");
      exchanged.className = "exchanged";
      exchanged.textContent = ` ⇄ demonstrated ${entry.demonstrated}`;
      labelCell.append(exchanged);
    }
    cell(row, `${entry.start.toFixed(2)}–${entry.end.toFixed(2)}${entry.take ? ` (take ${entry.take})` : ""}`, "number");
    cell(row, p.duration.toFixed(2), "number");
    cell(row, p.peak_force.toFixed(1), "number");
    cell(row, p.mean_force.toFixed(1), "number");
    cell(row, (p.path_length * 1000).toFixed(0), "number");
    const stage = document.createElement("span");
    stage.className = `stage ${entry.stage}`;
    stage.textContent = entry.stage;
    cell(row, stage);
    const actions = cell(row, "");
    if (entry.editable && entry.uncertain) {
      actions.append(button("confirm", "the label is right: keep it", () =>
        edit({ op: "relabel", position, label: entry.label })));
    }
    if (entry.editable) {
      if (canMerge) {
        actions.append(button("merge ↓", "merge with the next skill", () => edit({ op: "merge", position })));
      }
      actions.append(
        button("split", "split at the time picked on the plot (else in the middle)", () => {
          const inside = cursorTime != null && cursorTime > entry.start && cursorTime < entry.end && entry.take === 0;
          edit({ op: "split", position, time: inside ? cursorTime : (entry.start + entry.end) / 2 });
        }),
        button("delete", "delete this skill", () => edit({ op: "delete", position })),
        button("replace", "the next recording takes this skill's place", () => edit({ op: "replace", position })),
      );
    }
    if (existing) existing.replaceWith(row);
    else body.append(row);
  });
  while (body.rows.length > program.length) body.deleteRow(-1);
}

/// A number for an input: what the stored value reads as in the page's unit.
function displayed(value, scale) {
  return String(Number((value * scale).toPrecision(4)));
}

/// The selected skill's parameters: the editable ones as number inputs (a changed one marked,
/// with what was demonstrated), the skills it can be exchanged for, the rest read-only.
function drawSegmentPanel() {
  const panel = $("segment-panel");
  const entry = session && selected != null ? session.program[selected] : null;
  panel.hidden = !entry || !entry.editable || representation !== "skills";
  if (panel.hidden) {
    panel.dataset.key = "";
    return;
  }
  // Rebuilt only when the segment changes, so a value being typed stays.
  const key = JSON.stringify([selected, entry.label, entry.start, entry.take, entry.editable_parameters]);
  if (panel.dataset.key === key) return;
  panel.dataset.key = key;
  const position = selected;
  $("segment-title").textContent = `skill ${position + 1}: ${entry.label}` +
    (entry.demonstrated !== entry.label ? ` (demonstrated as ${entry.demonstrated})` : "");
  const choices = exchangeable.includes(entry.label) ? exchangeable : [entry.label];
  const exchange = $("exchange");
  exchange.replaceChildren(...choices.map((name) => {
    const option = document.createElement("option");
    option.value = option.textContent = name;
    return option;
  }));
  exchange.value = entry.label;
  exchange.disabled = choices.length < 2;
  exchange.onchange = () => edit({ op: "exchange", position, skill: exchange.value });
  const rows = entry.editable_parameters.map((p) => {
    const row = document.createElement("tr");
    row.className = "parameter";
    row.dataset.name = p.name;
    if (p.original != null) row.classList.add("changed");
    cell(row, p.name.replace(/_/g, " ")).title = p.meaning;
    const input = document.createElement("input");
    input.type = "number";
    input.step = "any";
    input.min = displayed(p.min, p.scale);
    input.max = displayed(p.max, p.scale);
    input.value = displayed(p.value, p.scale);
    input.setAttribute("aria-label", `${p.name} [${p.unit}]`);
    input.onchange = () => {
      const value = Number(input.value);
      if (input.value === "" || !Number.isFinite(value)) return showError(new Error(`${p.name}: not a number`));
      edit({ op: "set_parameter", position, name: p.name, value: value / p.scale });
    };
    cell(row, input);
    cell(row, p.unit);
    cell(row, p.original != null ? displayed(p.original, p.scale) : "", "number");
    const actions = cell(row, "");
    if (p.original != null) {
      actions.append(button("reset", "back to the demonstrated value", () =>
        edit({ op: "set_parameter", position, name: p.name, value: p.original })));
    }
    return row;
  });
  $("parameters").hidden = !rows.length;
  $("parameters").tBodies[0].replaceChildren(...rows);
  $("specific").textContent = specificText(entry);
}

/// The skill's other parameters, read-only: numbers and short vectors as they are stored.
function specificText(entry) {
  const specific = entry.parameters.specific;
  if (!specific) return "no skill parameters";
  const editable = new Set(entry.editable_parameters.map((p) => p.name));
  return Object.entries(specific)
    .filter(([name]) => name !== "type" && !editable.has(name))
    .map(([name, value]) => {
      if (typeof value === "number") return `${name}: ${Number(value.toPrecision(4))}`;
      if (Array.isArray(value) && value.every((v) => typeof v === "number")) {
        return `${name}: [${value.map((v) => Number(v.toPrecision(3))).join(", ")}]`;
      }
      return `${name}: ${Array.isArray(value) ? value.length : 1} entries`;
    })
    .join("\n");
}

/// The run on the simulated robot: its state, the executed and recognised skills on the
/// execution's clock, its signals and the per-skill outcomes.
function drawExecution() {
  const status = $("execute-status");
  const execution = session && session.execution;
  const running = executing || Boolean(execution && execution.running);
  $("execute").disabled = !session || running || session.live_take != null;
  let text = "";
  let kind = "";
  if (running) text = "running on the simulated robot…";
  else if (executeError) [text, kind] = [executeError, "error"];
  else if (execution && execution.error) [text, kind] = [`the run failed: ${execution.error}`, "error"];
  else if (execution && execution.result) {
    const r = execution.result;
    const met = r.outcomes.filter((o) => o.success).length;
    text = `${met} of ${r.outcomes.length} skills met their goals; recognised again: ${r.check.sequence_equal ? "the program's sequence" : "another sequence"}, C = ${r.check.accuracy.toFixed(3)}`;
    if (session.execution_outdated) [text, kind] = [`${text} — the program has changed since this run`, "outdated"];
  } else if (session && !session.simulated_scene) {
    text = "this session's demonstration has no simulated scene";
  }
  status.textContent = text;
  status.className = kind;
  const result = execution && !running ? execution.result : null;
  $("execution").hidden = !result;
  if (!result) return;
  const points = result.points;
  const start = points.length ? points[0][0] : 0;
  const range = [start, Math.max(start + 1, points.length ? points[points.length - 1][0] : 1)];
  const box = $("execution-timeline");
  const width = box.clientWidth || 800;
  const height = box.clientHeight || 64;
  const x = (t) => ((t - range[0]) / (range[1] - range[0])) * width;
  const rows = [
    ["executed", result.executed],
    ["recognised", result.recognised.segments],
  ];
  const children = [];
  rows.forEach(([name, spans], i) => {
    const top = 2 + i * (height / 2);
    for (const s of spans) {
      const left = x(s.start);
      const w = Math.max(1, x(s.end) - left);
      const block = svg("rect", { x: left, y: top, width: w, height: height / 2 - 4, fill: colors[s.label] || "#444", class: `execution-block ${name}`, "data-label": s.label });
      block.append(svg("title", {}, `${name}: ${s.label} ${s.start.toFixed(2)}-${s.end.toFixed(2)} s`));
      children.push(block);
      if (w > 40) children.push(svg("text", { x: left + 3, y: top + 13, fill: "#fff" }, s.label.replace(/_/g, " ")));
    }
    children.push(svg("text", { x: width - 70, y: top + 13 }, name));
  });
  box.setAttribute("viewBox", `0 0 ${width} ${height}`);
  box.replaceChildren(...children);
  drawPlots($("execution-plots"), points, result.executed, range, null);
  const number = (v, digits) => (v == null ? "" : v.toFixed(digits));
  $("outcomes").tBodies[0].replaceChildren(...result.outcomes.map((o) => {
    const row = document.createElement("tr");
    row.className = `outcome ${o.success ? "met" : "failed"}`;
    row.dataset.skill = o.skill;
    row.dataset.segment = o.segment;
    if (o.achieved_force != null) row.dataset.achieved = o.achieved_force;
    if (o.target_force != null) row.dataset.target = o.target_force;
    cell(row, String(o.segment + 1));
    cell(row, o.skill);
    cell(row, o.success ? "ok" : "FAILED");
    cell(row, number(o.target_force, 1), "number");
    cell(row, number(o.achieved_force, 1), "number");
    cell(row, number(o.final_pose_error * 1000, 1), "number");
    cell(row, o.summary);
    return row;
  }));
}

async function execute() {
  executing = true;
  executeError = null;
  scheduleDraw();
  try {
    const answer = await jsonPost(`/api/sessions/${session.id}/execute`, {});
    session.execution = answer.execution;
  } catch (err) {
    executeError = String(err.message || err);
  } finally {
    executing = false;
    scheduleDraw();
  }
}

function drawTimelineList(table) {
  const points = timelineEntries(shownTake());
  $("program-title").textContent = `time-line representation: ${points.length} entries`;
  table.tHead.innerHTML = "<tr><th>#</th><th>entry</th><th>time [s]</th><th>position [m]</th></tr>";
  const rows = points.map((point, i) => {
    const row = document.createElement("tr");
    row.className = "timeline-entry";
    cell(row, String(i + 1));
    cell(row, point.gripper === "moving" ? "fingers start moving" : point.gripper ? `${point.gripper} gripper` : "point");
    cell(row, point.time.toFixed(2), "number");
    cell(row, point.position.map((v) => v.toFixed(3)).join(", "), "number");
    return row;
  });
  table.tBodies[0].dataset.view = "timeline";
  table.tBodies[0].replaceChildren(...rows);
}

function select(position) {
  selected = position === selected ? null : position;
  scheduleDraw();
}

async function edit(request) {
  try {
    showError(null);
    const state = await jsonPost(`/api/sessions/${session.id}/edit`, request);
    Object.assign(session, state);
    scheduleDraw();
  } catch (err) {
    showError(err);
  }
}

// ---- controls ----------------------------------------------------------------------------

function speed() {
  return Number($("speed").value);
}

async function action(work) {
  try {
    showError(null);
    await work();
  } catch (err) {
    showError(err);
  }
}

$("new-session").onclick = () => action(newSession);
$("sessions").onchange = () => action(() => openSession($("sessions").value));
$("simulate").onclick = () =>
  action(() =>
    jsonPost(`/api/sessions/${session.id}/simulate`, {
      task: $("sim-task").value,
      user: Number($("sim-user").value),
      rate: Number($("sim-rate").value),
      speed: speed(),
    }),
  );
$("replay").onclick = () =>
  action(async () => {
    const file = $("replay-file").files[0];
    if (!file) throw new Error("choose a CSV file first");
    await api(`/api/sessions/${session.id}/replay?speed=${speed()}`, {
      method: "POST",
      headers: { "content-type": "text/csv" }, // the file's own type depends on the system
      body: file,
    });
  });
$("stop").onclick = () => action(() => jsonPost(`/api/sessions/${session.id}/stop`));
$("adapt").onclick = () =>
  action(async () => {
    const answer = await jsonPost(`/api/sessions/${session.id}/adapt`, { held_out: $("held-out").value });
    session.adapt = answer.adapt;
    scheduleDraw();
  });
$("switch-model").onclick = () =>
  action(async () => {
    const model = $("model-choice").value;
    if (session.can_undo && !confirm(`Recognising the takes with ${model} resets the edit log. Switch?`)) return;
    Object.assign(session, await jsonPost(`/api/sessions/${session.id}/model`, { model }));
    scheduleDraw();
  });
$("execute").onclick = execute;
$("undo").onclick = () => edit({ op: "undo" });
$("redo").onclick = () => edit({ op: "redo" });
for (const radio of document.querySelectorAll("input[name=representation]")) {
  radio.onchange = () => {
    representation = radio.value;
    scheduleDraw();
  };
}
$("plots").onclick = (event) => {
  const shown = shownTake();
  if (!shown) return;
  const [t0, t1] = timeRange(shown);
  const box = event.target.getBoundingClientRect();
  cursorTime = t0 + ((event.clientX - box.left) / box.width) * (t1 - t0);
  scheduleDraw();
};
$("timeline-source").onchange = () => {
  timelineSource = $("timeline-source").value;
  scheduleDraw();
};
window.onresize = scheduleDraw;
start().catch(showError);
