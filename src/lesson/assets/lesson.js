// The lesson's script. It solves nothing: every number it shows is an answer of hyperstat's
// API (`hyperstat serve`), or the same answer computed ahead (`hyperstat lesson`, data.js).
// It lays out drawings, wires the controls and animates the gears. The one computation is in
// the offline copy, for loads the student types: it multiplies the ring's exact solution
// operator, computed ahead by hyperstat (`ring_operator?g=G`), with the typed rationals in
// exact fraction arithmetic (see "offline copy: typed loads" below).
"use strict";

const STATIC = window.LESSON_DATA || null;
const SVG = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);

// One request: the same string in both modes ("ring?g=5&seed=1").
async function api(req) {
  if (STATIC) {
    if (Object.prototype.hasOwnProperty.call(STATIC, req)) return STATIC[req];
    if (req.startsWith("ring?") && parseQuery(req.slice(5)).has("loads")) return typedRing(req.slice(5));
    throw new Error(req + ": not computed ahead (run `hyperstat serve` for this)");
  }
  const r = await fetch("/api/" + req);
  const j = await r.json();
  if (!r.ok) throw new Error(j.error);
  return j;
}

function showError(e) { $("error").textContent = e ? String(e.message || e) : ""; }

function el(tag, attrs, parent) {
  const e = document.createElementNS(SVG, tag);
  for (const k in attrs) e.setAttribute(k, attrs[k]);
  if (parent) parent.appendChild(e);
  return e;
}

function clear(node) { while (node.firstChild) node.removeChild(node.firstChild); }

function verdict(node, text, good) {
  node.textContent = text;
  node.classList.toggle("good", good === true);
  node.classList.toggle("bad", good === false);
}

// ---------------------------------------------------------------- tabs (arrow keys move)
const TABS = ["gears", "loads", "packing", "friction"];
function showTab(name, focus) {
  for (const t of TABS) {
    const on = t === name;
    $("tab-" + t).setAttribute("aria-selected", on ? "true" : "false");
    $("tab-" + t).tabIndex = on ? 0 : -1;
    $("page-" + t).hidden = !on;
  }
  if (focus) $("tab-" + name).focus();
  if (name === "friction") loadCone();
}
for (const t of TABS) {
  $("tab-" + t).addEventListener("click", () => showTab(t, false));
  $("tab-" + t).addEventListener("keydown", (ev) => {
    const i = TABS.indexOf(t);
    if (ev.key === "ArrowRight") showTab(TABS[(i + 1) % 4], true);
    if (ev.key === "ArrowLeft") showTab(TABS[(i + 3) % 4], true);
  });
}

// ---------------------------------------------------------------- ring drawing (layout only)
function ringLayout(g) {
  const s = Math.sin(Math.PI / g);
  const rc = 1 / (1 + s);
  const pts = [];
  for (let n = 0; n < g; n++) {
    const th = Math.PI / 2 - 2 * Math.PI * n / g;
    pts.push([rc * Math.cos(th), -rc * Math.sin(th)]);
  }
  return { pts: pts, r: rc * s };
}

// ---------------------------------------------------------------- offline copy: typed loads
// `ring?g=G&loads=…[&beta=B]` answered without the server: the request is read as the server
// reads it (src/lesson/mod.rs: Query::parse, then `ring`; src/exact/lesson.rs: parse_rational,
// parse_loads), with the same one-line errors, and the answer is y = M x, M the operator of
// `ring_operator?g=G` (hyperstat's exact solves of a basis of the loads; see
// src/lesson/operator.rs) and x the typed loads (then β): no formula of the ring is written here.

// Exact rationals: { n, d } BigInts, d > 0, in lowest terms; printed "p" or "p/q" like hyperstat.
function gcd(a, b) { if (a < 0n) a = -a; while (b) [a, b] = [b, a % b]; return a; }
function frac(n, d) {
  if (d < 0n) { n = -n; d = -d; }
  const g = gcd(n, d) || 1n;
  return { n: n / g, d: d / g };
}
const ZERO = frac(0n, 1n);
function fadd(a, b) { return frac(a.n * b.d + b.n * a.d, a.d * b.d); }
function fmul(a, b) { return frac(a.n * b.n, a.d * b.d); }
function fstr(a) { return a.d === 1n ? String(a.n) : a.n + "/" + a.d; }
function fread(s) { const [p, q] = s.split("/"); return frac(BigInt(p), BigInt(q || "1")); }

// The server's parse_rational: p, p/q (q ≠ 0) or a decimal (1.25 = 5/4), at most 40 bytes.
function parseRational(text) {
  const s = text.trim();
  if (s === "" || new TextEncoder().encode(s).length > 40) return null;
  const int = (t) => (/^[+-]?[0-9]+$/.test(t) ? BigInt(t) : null);
  const slash = s.indexOf("/");
  if (slash >= 0) {
    const p = int(s.slice(0, slash)), q = int(s.slice(slash + 1));
    return p === null || q === null || q === 0n ? null : frac(p, q);
  }
  const dot = s.indexOf(".");
  if (dot >= 0) {
    const a = s.slice(0, dot), b = s.slice(dot + 1);
    if (!/^[0-9]+$/.test(b)) return null;
    const whole = a === "" || a === "-" || a === "+" ? 0n : int(a);
    if (whole === null) return null;
    const f = frac(BigInt(b), 10n ** BigInt(b.length));
    return fadd(frac(whole, 1n), a.startsWith("-") ? frac(-f.n, f.d) : f);
  }
  const n = int(s);
  return n === null ? null : frac(n, 1n);
}

// The server's errors: "parameter `name`: reason", values quoted and cut at 40 characters.
function paramError(name, reason) { return new Error("parameter `" + name + "`: " + reason); }
function quoted(s) { return JSON.stringify(Array.from(s).slice(0, 40).join("")); }

// The server's Query::parse: `key=value` pairs split at `&`, percent-decoded, `+` a space.
function parseQuery(query) {
  const decode = (s) => {
    if (/%(?![0-9A-Fa-f]{2})/.test(s)) throw paramError("query", "bad percent escape in " + quoted(s));
    try { return decodeURIComponent(s.replace(/\+/g, " ")); } catch (_) { throw paramError("query", "not UTF-8 after decoding"); }
  };
  const m = new Map();
  for (const part of query.split("&").filter((p) => p !== "")) {
    const i = part.indexOf("=");
    const k = decode(i < 0 ? part : part.slice(0, i)), v = decode(i < 0 ? "" : part.slice(i + 1));
    if (!m.has(k)) m.set(k, v);
  }
  return m;
}

function typedRing(query) {
  const bytes = new TextEncoder().encode(query).length;
  if (bytes > 4096) throw paramError("query", bytes + " bytes; at most 4096");
  const q = parseQuery(query);
  const key = "ring_operator?g=" + q.get("g");
  if (!Object.prototype.hasOwnProperty.call(STATIC, key)) throw new Error("ring?" + query + ": not computed ahead (run `hyperstat serve` for this)");
  const op = STATIC[key];
  const g = op.g;
  let beta = null;
  if (q.has("beta")) {
    beta = parseRational(q.get("beta"));
    if (beta === null) throw paramError("beta", quoted(q.get("beta")) + " is not a rational (p, p/q or a decimal)");
  }
  const items = q.get("loads").split(",");
  const e = items.map((t, n) => {
    const v = parseRational(t);
    if (v === null) throw paramError("loads", "value " + n + " (" + quoted(t) + ") is not a rational (p, p/q or a decimal)");
    return v;
  });
  if (e.length !== g) throw paramError("loads", e.length + " values for G = " + g + " grains (one load per grain)");
  const even = g % 2 === 0;
  if (beta !== null && !even) throw paramError("beta", "G = " + g + " is odd: its loads fix β, which cannot be chosen");
  const dotRow = (row, x) => row.reduce((acc, m, j) => fadd(acc, fmul(fread(m), x[j])), ZERO);
  const cond = dotRow(op.condition, e);
  const solvable = !even || cond.n === 0n;
  let y = null;
  if (solvable) {
    const m = beta !== null ? op.with_beta : op.plain;
    const x = beta !== null ? e.concat([beta]) : e;
    y = m.map((row) => fstr(dotRow(row, x)));
  }
  return {
    g: g, parity: op.parity, loads: e.map(fstr), solvable: solvable,
    f_t: y ? y.slice(0, g) : [], alpha: y ? y[g] : null, beta: y ? y[g + 1] : null,
    half_sum_of_loads: fstr(dotRow(op.half_sum, e)), alternating_sum_of_loads: fstr(cond),
    beta_chosen: beta === null ? null : fstr(beta), beta_free: even,
  };
}

// ---------------------------------------------------------------- page 1: gears
let ring = null;
let anim = null;

function drawGears(angle) {
  const svg = $("ring-svg");
  clear(svg);
  const g = ring.g;
  const L = ringLayout(g);
  const cls = ring.parity;
  const signs = ring.parity === "even" ? ring.rotation : ring.null_space.length ? ring.null_space : null;
  for (let n = 0; n < g; n++) {
    const [x, y] = L.pts[n];
    el("circle", { cx: x, cy: y, r: L.r * 0.97, class: "gear " + cls, "data-grain": n }, svg);
    // A spoke shows the disk's turn: the allowed rotation (even), a small try that snaps back (odd).
    const sign = ring.parity === "even" ? ring.rotation[n] : (n % 2 === 0 ? 1 : -1);
    const a = angle * sign;
    el("line", { x1: x, y1: y, x2: x + 0.9 * L.r * Math.cos(a), y2: y - 0.9 * L.r * Math.sin(a), class: "spoke" }, svg);
    const t = el("text", { x: x, y: y + 0.25 * L.r, "font-size": 0.5 * L.r, "text-anchor": "middle" }, svg);
    t.textContent = n;
  }
  if (ring.frustrated_contact !== null && anim && anim.jammed) {
    const c = ring.frustrated_contact;
    const [xa, ya] = L.pts[c], [xb, yb] = L.pts[(c + 1) % g];
    const mx = (xa + xb) / 2, my = (ya + yb) / 2, d = 0.35 * L.r;
    const grp = el("g", { class: "frustrated", id: "frustrated-mark", "data-contact": c }, svg);
    el("line", { x1: mx - d, y1: my - d, x2: mx + d, y2: my + d }, grp);
    el("line", { x1: mx - d, y1: my + d, x2: mx + d, y2: my - d }, grp);
  }
  void signs;
}

function drawMatrix(table, m) {
  clear(table);
  if (!m) return;
  m.forEach((row, i) => {
    const tr = document.createElement("tr");
    row.forEach((v, j) => {
      const td = document.createElement("td");
      td.textContent = v;
      td.dataset.i = i; td.dataset.j = j;
      if (v !== 0) td.className = "one";
      tr.appendChild(td);
    });
    table.appendChild(tr);
  });
}

// Each control's latest request wins: an answer that arrives after a newer request is dropped.
const seq = {};
function ticket(name) { seq[name] = (seq[name] || 0) + 1; const t = seq[name]; return () => seq[name] === t; }

async function loadRing() {
  const g = Number($("g").value);
  $("g-out").textContent = g;
  const current = ticket("ring");
  try {
    const r = await api("ring?g=" + g + "&seed=1");
    if (!current()) return;
    ring = r;
    showError(null);
  } catch (e) { showError(e); return; }
  anim = null;
  drawGears(0);
  drawMatrix($("matrix"), ring.matrix);
  $("det").textContent = ring.det;
  $("rank").textContent = ring.rank;
  $("rank-of").textContent = ring.g;
  $("null").textContent = ring.null_space.length ? "(" + ring.null_space.join(", ") + ")" : "none: only the zero rotation";
  $("turn-status").textContent = "";
  $("turn-status").className = "verdict";
}

function turn() {
  if (!ring) return;
  const even = ring.parity === "even";
  const reduce = window.matchMedia && window.matchMedia("(prefers-reduced-motion: reduce)").matches;
  const t0 = performance.now();
  const dur = reduce ? 0 : 1500;
  const msg = even
    ? "turns: neighbours counter-rotate, (" + ring.rotation.join(", ") + ")"
    : "jams: contact " + ring.frustrated_contact + " (grains " + ring.frustrated_contact + " and 0) is frustrated";
  anim = { jammed: false };
  const step = (now) => {
    const p = dur ? Math.min(1, (now - t0) / dur) : 1;
    // Even: a full turn. Odd: a small try, then back to rest: the only rotation is none.
    const angle = even ? 2 * Math.PI * p : 0.3 * Math.sin(Math.PI * p);
    if (p >= 1 && !even) anim.jammed = true;
    drawGears(angle);
    if (p < 1) requestAnimationFrame(step);
    else verdict($("turn-status"), msg, even);
  };
  requestAnimationFrame(step);
}

$("g").addEventListener("input", loadRing);
$("turn").addEventListener("click", turn);

// ---------------------------------------------------------------- page 2: loads
let loads = null;
let typed = null; // loads typed in the inputs, else the seed's

function loadsRequest() {
  const g = Number($("loads-g").value);
  const even = g % 2 === 0;
  let q;
  if (typed && typed.length === g) q = "ring?g=" + g + "&loads=" + typed.map(encodeURIComponent).join(",");
  else q = "ring?g=" + g + "&seed=" + $("seed").value + ($("unbalance").checked ? "&unbalance=1" : "");
  if (even && !$("unbalance").checked) q += "&beta=" + $("beta-slider").value;
  return q;
}

function drawLoadInputs() {
  const box = $("load-inputs");
  clear(box);
  loads.loads.forEach((v, n) => {
    const inp = document.createElement("input");
    inp.type = "text"; inp.id = "e-" + n; inp.value = v;
    inp.setAttribute("aria-label", "load e_" + n);
    inp.addEventListener("change", () => {
      typed = loads.loads.map((_, m) => $("e-" + m).value.trim());
      refreshLoads();
    });
    box.appendChild(inp);
  });
  $("load-note").textContent = "(type any rational: 3, -1/2, 0.25; Enter)" + (STATIC
    ? " · offline: hyperstat's precomputed exact operator is applied; `hyperstat serve` solves each request"
    : "");
}

function drawLoadsRing() {
  const svg = $("loads-svg");
  clear(svg);
  const g = loads.g;
  const L = ringLayout(g);
  for (let n = 0; n < g; n++) {
    const [x, y] = L.pts[n];
    el("circle", { cx: x, cy: y, r: L.r * 0.97, class: "gear " + loads.parity }, svg);
    const t = el("text", { x: x, y: y + 0.1 * L.r, "font-size": 0.4 * L.r, "text-anchor": "middle" }, svg);
    t.textContent = "e" + n + "=" + loads.loads[n];
  }
  loads.f_t.forEach((f, n) => {
    const [xa, ya] = L.pts[n], [xb, yb] = L.pts[(n + 1) % g];
    const t = el("text", { x: (xa + xb) / 2 * 0.75, y: (ya + yb) / 2 * 0.75, "font-size": 0.09, "text-anchor": "middle", class: "force" }, svg);
    t.textContent = "f" + n + "=" + f;
  });
}

async function refreshLoads() {
  const g = Number($("loads-g").value);
  $("loads-g-out").textContent = g;
  const even = g % 2 === 0;
  const slider = $("beta-slider");
  slider.disabled = !even || $("unbalance").checked || !!typed;
  $("beta-out").textContent = slider.disabled ? "" : slider.value;
  $("beta-note").textContent = !even ? "odd ring: the loads fix β" : (slider.disabled ? "β is a parameter only when the condition holds (load sets)" : "the family's parameter");
  const current = ticket("loads");
  try {
    const r = await api(loadsRequest());
    if (!current()) return;
    loads = r;
    showError(null);
  } catch (e) { showError(e); return; }
  drawLoadInputs();
  $("altsum").textContent = loads.alternating_sum_of_loads;
  verdict($("solvable"), loads.solvable ? (even ? "holds: a family of solutions" : "odd ring: always one solution") : "fails: no solution", loads.solvable);
  const table = $("forces");
  clear(table);
  const head = document.createElement("tr");
  const body = document.createElement("tr");
  const th = document.createElement("th"); th.textContent = "f_n"; head.appendChild(th);
  const th2 = document.createElement("th"); th2.textContent = "N"; body.appendChild(th2);
  loads.f_t.forEach((f, n) => {
    const h = document.createElement("th"); h.textContent = n; head.appendChild(h);
    const d = document.createElement("td"); d.textContent = f; d.id = "f-" + n; body.appendChild(d);
  });
  table.appendChild(head); table.appendChild(body);
  $("alpha").textContent = loads.alpha === null ? "— (no solution)" : loads.alpha;
  $("halfsum").textContent = loads.half_sum_of_loads;
  $("beta").textContent = loads.beta === null ? "— (no solution)" : loads.beta;
  drawLoadsRing();
}

$("loads-g").addEventListener("input", () => { typed = null; refreshLoads(); });
$("seed").addEventListener("change", () => { typed = null; refreshLoads(); });
$("unbalance").addEventListener("change", () => { typed = null; refreshLoads(); });
$("beta-slider").addEventListener("input", refreshLoads);

// ---------------------------------------------------------------- page 3: a real packing
let scene = null;
let sceneId = null;
let selected = 0;
let cone = null;

function bounds(disks) {
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (const d of disks) {
    x0 = Math.min(x0, d[0] - d[2]); x1 = Math.max(x1, d[0] + d[2]);
    y0 = Math.min(y0, d[1] - d[2]); y1 = Math.max(y1, d[1] + d[2]);
  }
  return [x0, y0, x1 - x0, y1 - y0];
}

function frame(svg) {
  clear(svg);
  const [x, y, w, h] = bounds(scene.disks);
  const pad = 0.02 * Math.max(w, h);
  svg.setAttribute("viewBox", (x - pad) + " " + (-(y + h) - pad) + " " + (w + 2 * pad) + " " + (h + 2 * pad));
  return el("g", { transform: "scale(1,-1)" }, svg);
}

// The translations at which a face is drawn: itself, and for a face that crosses a periodic
// cell's edge (unwrapped by the server) its images one period over, clipped to the cell.
function images(l) {
  const c = scene.cell;
  if (!c || !l.wrapped) return [[0, 0]];
  const xs = c.periodic[0] ? [-c.lx, 0, c.lx] : [0];
  const ys = c.periodic[1] ? [-c.ly, 0, c.ly] : [0];
  const out = [];
  for (const dx of xs) for (const dy of ys) out.push([dx, dy]);
  return out;
}

function drawPacking() {
  const root = frame($("packing-svg"));
  const c = scene.cell;
  if (c) {
    const clip = el("clipPath", { id: "cell-clip" }, root);
    el("rect", { x: c.x0, y: c.y0, width: c.lx, height: c.ly }, clip);
  }
  scene.loops.forEach((l, i) => {
    if (!l.polygon) return;
    const cls = "face " + l.parity + (l.outer ? " outer" : "") + (i === selected ? " selected" : "");
    for (const [dx, dy] of images(l)) {
      const pts = l.polygon.map((p) => (p[0] + dx) + "," + (p[1] + dy)).join(" ");
      const attrs = { points: pts, class: cls, "data-loop": i, "vector-effect": "non-scaling-stroke", "stroke-width": 0.5 };
      if (c && l.wrapped) attrs["clip-path"] = "url(#cell-clip)";
      const p = el("polygon", attrs, root);
      p.addEventListener("click", () => selectFace(i));
    }
  });
  for (const d of scene.disks) {
    el("circle", { cx: d[0], cy: d[1], r: d[2], class: "disk" + (d[4] ? "" : " rattler"), "vector-effect": "non-scaling-stroke", "stroke-width": 0.5 }, root);
  }
}

async function selectFace(i) {
  if (!scene) return;
  const n = scene.loops.length;
  selected = ((i % n) + n) % n;
  $("face").value = selected;
  for (const p of $("packing-svg").querySelectorAll("polygon.selected")) p.classList.remove("selected");
  for (const poly of $("packing-svg").querySelectorAll('polygon[data-loop="' + selected + '"]')) poly.classList.add("selected");
  const l = scene.loops[selected];
  const current = ticket("face");
  if (!scene.has_file_forces) await ensureCone();
  if (!current()) return;
  const box = $("face-info");
  clear(box);
  const line = (label, value, id) => {
    const p = document.createElement("p");
    p.textContent = label + " ";
    const b = document.createElement("b"); b.textContent = value; b.id = id; p.appendChild(b);
    box.appendChild(p);
  };
  line("Face " + l.face + ": G =", l.length, "face-g");
  line("parity", l.parity + (l.outer ? " (the outer face)" : "") + (l.through_wall ? ", through a wall" : ""), "face-parity");
  line("grains", l.grains.join(", "), "face-grains");
  if (l.row === null) line("row:", "none: the dropped face (its row depends on the others)", "face-row");
  else line("row:", l.system_row + " of the augmented system (after the " + scene.torque_rows + " torque rows): " + (l.parity === "odd" ? "α" : "β") + " = " +
    l.row_entries.map((e) => (e[1] > 0 ? "+" : "−") + "f" + e[0]).join(" ") + " = 0", "face-row");
  if (scene.has_file_forces) {
    line("loop sums of the file's forces: α =", l.file_alpha.toPrecision(6) + ", β = " + l.file_beta.toPrecision(6), "face-sums");
  } else {
    if (cone && cone.loop_alpha) line("loop sums of the cone network at μ = " + cone.mu + ": α =", cone.loop_alpha[selected].toPrecision(6) + " N, β = " + cone.loop_beta[selected].toPrecision(6) + " N", "face-sums");
    else line("loop sums:", "no network at μ = " + (cone ? cone.mu : "?") + " (infeasible; raise μ on page 4)", "face-sums");
  }
}

async function showRank() {
  const m = Number($("rows").value);
  const current = ticket("rank");
  try {
    const r = await api("rank?id=" + sceneId + "&rows=" + m);
    if (!current()) return;
    $("rows-count").textContent = r.loop_rows;
    $("rank-rows").textContent = r.rows;
    $("rank-cols").textContent = r.cols;
    $("rank-value").textContent = r.rank;
    verdict($("rank-square"), r.square ? (r.full_row_rank ? "square, full rank" : "square, singular") : r.rows_short + " rows short of square", r.square ? r.full_row_rank : null);
    $("rank-cert").textContent = r.certificate;
    showError(null);
  } catch (e) { showError(e); }
}

function setRows(m) {
  const s = $("rows");
  s.value = Math.max(0, Math.min(Number(s.max), m));
  showRank();
}

async function loadScene(id) {
  const current = ticket("scene");
  try {
    const s = await api("scene?id=" + id);
    if (!current()) return;
    scene = s;
    showError(null);
  } catch (e) { showError(e); return; }
  sceneId = id;
  cone = null;
  selected = 0;
  const e = scene.report.euler;
  $("k").textContent = e.k; $("eg").textContent = e.g; $("lambda").textContent = e.lambda; $("eps").textContent = e.epsilon;
  verdict($("euler-holds"), e.holds ? "holds" : "fails", e.holds);
  $("odd").textContent = scene.report.loops.odd; $("even").textContent = scene.report.loops.even;
  $("face").max = scene.loops.length - 1;
  $("rows").max = scene.loop_rows;
  $("rows").value = 0;
  $("friction-scene").textContent = scene.name;
  drawPacking();
  await showRank();
  await selectFace(0);
  if (!$("page-friction").hidden) loadCone();
}

async function loadScenes(select) {
  const list = await api("scenes");
  const s = $("scene");
  clear(s);
  for (const x of list) {
    const o = document.createElement("option");
    o.value = x.id; o.textContent = x.name + " (" + x.grains + " grains)";
    s.appendChild(o);
  }
  s.value = select || list[0].id;
  await loadScene(s.value);
}

$("scene").addEventListener("change", () => loadScene($("scene").value));
$("face").addEventListener("change", () => selectFace(Number($("face").value)));
$("face-prev").addEventListener("click", () => selectFace(selected - 1));
$("face-next").addEventListener("click", () => selectFace(selected + 1));
$("rows").addEventListener("input", showRank);
$("rows-plus1").addEventListener("click", () => setRows(Number($("rows").value) + 1));
$("rows-plus100").addEventListener("click", () => setRows(Number($("rows").value) + 100));
$("rows-all").addEventListener("click", () => setRows(Number($("rows").max)));

$("upload").addEventListener("change", async () => {
  const f = $("upload").files[0];
  if (!f) return;
  $("upload-error").textContent = "";
  const r = await fetch("/api/upload?name=" + encodeURIComponent(f.name), { method: "POST", body: f });
  const j = await r.json();
  if (!r.ok) { $("upload-error").textContent = j.error; return; }
  await loadScenes(j.id);
});

// ---------------------------------------------------------------- page 4: friction
function muText() { return (Number($("mu").value) / 20).toFixed(2); }

async function ensureCone() {
  if (!sceneId) return;
  const want = "cone?id=" + sceneId + "&mu=" + muText();
  if (cone && cone.request === want) return;
  try {
    const c = await api(want);
    if ("cone?id=" + sceneId + "&mu=" + muText() !== want) return;
    cone = Object.assign({ request: want }, c);
  } catch (e) { showError(e); }
}

function drawCone() {
  const root = frame($("cone-svg"));
  const edge = new Set(cone && cone.edge_contacts ? cone.edge_contacts : []);
  scene.contacts.forEach((c, i) => {
    el("line", { x1: c[0], y1: c[1], x2: c[2], y2: c[3], class: "contact" + (edge.has(i) ? " edge" : ""), "data-contact": i, "vector-effect": "non-scaling-stroke", "stroke-width": edge.has(i) ? 2.5 : 1 }, root);
  });
}

async function loadCone() {
  if (!scene) return;
  $("mu-out").textContent = muText();
  const current = ticket("cone");
  await ensureCone();
  if (!cone || !current()) return;
  const ok = cone.feasible === "feasible";
  verdict($("verdict"), cone.feasible === null ? "not checked" : cone.feasible, cone.feasible === null ? null : ok);
  $("cone-status").textContent = cone.status || "";
  $("at-edge").textContent = cone.at_cone_edge === null ? "—" : cone.at_cone_edge;
  $("max-mob").textContent = cone.max_mobilization === null ? "—" : cone.max_mobilization.toPrecision(6);
  $("recheck").textContent = cone.recheck || "";
  drawCone();
  try {
    const m = await api("mu_min?id=" + sceneId);
    if (!current()) return;
    $("mu-min").textContent = m.mu_min ? m.mu_min.mu_min.toPrecision(6) : "—";
  } catch (e) { showError(e); }
}

$("mu").addEventListener("input", async () => { await loadCone(); if (scene) selectFace(selected); });

// ---------------------------------------------------------------- start
async function start() {
  $("mode").textContent = STATIC
    ? "Offline copy (hyperstat lesson): every answer was computed ahead by hyperstat (for typed loads, its exact solution operator)."
    : "Live from hyperstat serve: every number is an answer of the library.";
  if (STATIC) { $("upload").hidden = true; $("upload-label").textContent = "(dropping a file needs `hyperstat serve`: the offline copy has no file readers)"; }
  await loadRing();
  await refreshLoads();
  await loadScenes(null);
  document.body.dataset.ready = "yes";
}
start().catch(showError);
