// petrikit view: the page's own script.  It knows no Petri-net semantics: every state,
// firing and binding comes from MODEL, which petrikit's engine wrote.
"use strict";
(function () {
  const SVG = "http://www.w3.org/2000/svg";
  const $ = (id) => document.getElementById(id);
  const places = MODEL.places, transitions = MODEL.transitions;
  const placeIndex = new Map(places.map((p, i) => [p.name, i]));
  let state = 0, clock = 0, history = [], scrubbing = null, traceStep = 0;

  function el(name, attrs, parent) {
    const node = document.createElementNS(SVG, name);
    for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
    if (parent) parent.appendChild(node);
    return node;
  }

  $("title").textContent = MODEL.name + " \u2014 " + places.length + " places, " +
    transitions.length + " transitions";

  // ------------------------------------------------------------ summary of a large net
  if (MODEL.summary) {
    const box = $("summary");
    box.hidden = false;
    box.textContent = "This net is too large to draw here (" + places.length +
      " places): a summary is shown. Places: " +
      places.slice(0, 200).map((p) => p.name).join(", ") +
      (places.length > 200 ? " ..." : "");
    $("net").style.display = "none";
    $("marking").textContent = "(summary)";
    window.petrikitReady = true;
    return;
  }

  // ------------------------------------------------------------ layout (d3-force)
  const started = performance.now();
  // start from the layers petrikit computed (distance from the marked places), so the
  // net reads left to right; the forces then untangle it
  const STEP = 70;
  const perLayer = new Map();
  const seat = (layer) => { const k = perLayer.get(layer) || 0; perLayer.set(layer, k + 1);
    return k; };
  const nodes = places.map((p) => ({ id: "p:" + p.name, kind: "place", name: p.name,
    layer: p.layer || 0 }))
    .concat(transitions.map((t, i) => ({ id: "t:" + t.name, kind: "transition",
      name: t.name, tindex: i, layer: t.layer || 0 })));
  for (const n of nodes) { n.x = n.layer * STEP; n.y = seat(n.layer) * 60; }
  for (const n of nodes) n.y -= (perLayer.get(n.layer) - 1) * 30;
  const links = MODEL.arcs.map((a) => ({ source: "p:" + a.place, target: "t:" + a.transition }));
  const simulation = d3.forceSimulation(nodes)
    .force("link", d3.forceLink(links).id((d) => d.id).distance(55).strength(0.8))
    .force("charge", d3.forceManyBody().strength(-160).distanceMax(400))
    .force("collide", d3.forceCollide(26))
    .force("x", d3.forceX((d) => d.layer * STEP).strength(0.25))
    .force("y", d3.forceY(0).strength(0.02))
    .stop();
  const ticks = nodes.length > 600 ? 200 : 300;
  for (let k = 0; k < ticks; k++) simulation.tick();
  window.petrikitLayoutMs = performance.now() - started;

  const xs = nodes.map((n) => n.x), ys = nodes.map((n) => n.y);
  const pad = 50;
  const minX = Math.min(...xs) - pad, minY = Math.min(...ys) - pad;
  const width = Math.max(...xs) - minX + pad, height = Math.max(...ys) - minY + pad;
  const net = $("net");
  net.setAttribute("viewBox", [minX, minY, width, height].join(" "));
  const defs = el("defs", {}, net);
  const marker = el("marker", { id: "arrow", viewBox: "0 0 10 10", refX: 10, refY: 5,
    markerWidth: 7, markerHeight: 7, orient: "auto-start-reverse" }, defs);
  el("path", { d: "M0,0 L10,5 L0,10 z", fill: "#666" }, marker);

  // zoom with the wheel, pan by dragging
  let view = [minX, minY, width, height], drag = null;
  const setView = () => net.setAttribute("viewBox", view.join(" "));
  net.addEventListener("wheel", (e) => {
    e.preventDefault();
    const box = net.getBoundingClientRect(), f = e.deltaY > 0 ? 1.15 : 1 / 1.15;
    const px = view[0] + (e.clientX - box.left) / box.width * view[2];
    const py = view[1] + (e.clientY - box.top) / box.height * view[3];
    view = [px - (px - view[0]) * f, py - (py - view[1]) * f, view[2] * f, view[3] * f];
    setView();
  }, { passive: false });
  net.addEventListener("mousedown", (e) => { drag = [e.clientX, e.clientY]; });
  window.addEventListener("mouseup", () => { drag = null; });
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    const box = net.getBoundingClientRect();
    view[0] -= (e.clientX - drag[0]) / box.width * view[2];
    view[1] -= (e.clientY - drag[1]) / box.height * view[3];
    drag = [e.clientX, e.clientY];
    setView();
  });

  const byId = new Map(nodes.map((n) => [n.id, n]));
  const arcLayer = el("g", {}, net), nodeLayer = el("g", {}, net);
  for (const a of MODEL.arcs) {
    const p = byId.get("p:" + a.place), t = byId.get("t:" + a.transition);
    const [from, to] = a.kind === "output" ? [t, p] : [p, t];
    const dx = to.x - from.x, dy = to.y - from.y, len = Math.hypot(dx, dy) || 1;
    const ux = dx / len, uy = dy / len;
    // how far from a node's centre its border is, along the arc: a circle of 18, or
    // the transition's 12 x 28 box (an arrow hidden under the box would not show)
    const border = (n) => n.kind === "place" ? 19 : Math.min(
      ux ? 7 / Math.abs(ux) : Infinity, uy ? 15 / Math.abs(uy) : Infinity);
    const r1 = border(from), r2 = border(to);
    const x1 = from.x + ux * r1, y1 = from.y + uy * r1;
    const x2 = to.x - ux * r2, y2 = to.y - uy * r2;
    const line = el("line", { x1, y1, x2, y2, class: "arc " + a.kind }, arcLayer);
    if (a.kind !== "inhibitor") line.setAttribute("marker-end", "url(#arrow)");
    else el("circle", { cx: x2, cy: y2, r: 4, fill: "white", stroke: "#666" }, arcLayer);
    if (a.label) {
      const label = el("text", { x: (x1 + x2) / 2, y: (y1 + y2) / 2 - 3, class: "label" },
        arcLayer);
      label.textContent = a.label.length > 12 ? a.label.slice(0, 11) + "\u2026" : a.label;
      el("title", {}, label).textContent = a.label;
    }
  }
  const placeTokens = [], placeGroups = [], transitionGroups = [];
  for (const n of nodes) {
    if (n.kind === "place") {
      const g = el("g", { class: "place", "data-name": n.name }, nodeLayer);
      el("circle", { cx: n.x, cy: n.y, r: 18 }, g);
      const tokens = el("text", { x: n.x, y: n.y + 4, "text-anchor": "middle",
        class: "tokens" }, g);
      const title = el("title", {}, g);
      const name = el("text", { x: n.x, y: n.y + 32, "text-anchor": "middle", class: "name" }, g);
      name.textContent = n.name;
      placeTokens.push([tokens, title]);
      placeGroups.push(g);
    } else {
      const t = transitions[n.tindex];
      const kind = t.kind === "after" ? " timed" : (t.kind === "on" ? " event" : "");
      const g = el("g", { class: "transition" + kind, "data-name": n.name }, nodeLayer);
      el("rect", { x: n.x - 6, y: n.y - 14, width: 12, height: 28 }, g);
      const title = el("title", {}, g);
      title.textContent = n.name + (t.kind === "after" ? " (after " + t.delay + ")" :
        t.kind === "on" ? " (on " + t.event + ")" : "");
      const name = el("text", { x: n.x, y: n.y - 18, "text-anchor": "middle", class: "name" }, g);
      name.textContent = n.name;
      g.addEventListener("click", () => clicked(n.tindex));
      transitionGroups.push(g);
    }
  }

  // ------------------------------------------------------------ the token game
  function edgesOf(s) { return s < MODEL.edges.length ? MODEL.edges[s] : []; }

  function show(marking) {
    const vector = [];
    places.forEach((p, i) => {
      const text = marking[p.name] || "";
      const [tokens, title] = placeTokens[i];
      tokens.textContent = text.length > 8 ? text.slice(0, 7) + "\u2026" : text;
      title.textContent = p.name + (p.info ? " \u2014 " + p.info : "") + ": " +
        (text || "empty");
      placeGroups[i].setAttribute("data-tokens", text);
      vector.push(p.plain ? Number(text || 0) : (text ? "{" + text + "}" : "{}"));
    });
    if (places.length <= 60) {
      $("marking").textContent = "[" + vector.join(", ") + "]";
    } else {
      const marked = places.filter((p) => marking[p.name]).map((p) => p.name +
        (p.plain && marking[p.name] === "1" ? "" : ": " + marking[p.name]));
      $("marking").textContent = marked.length + " marked places: " +
        marked.slice(0, 30).join(", ") + (marked.length > 30 ? ", \u2026" : "");
    }
  }

  function render() {
    $("choices").textContent = "";
    if (scrubbing === null) show(MODEL.states[state]);
    const enabled = new Set(edgesOf(state).map((e) => e[0]));
    transitionGroups.forEach((g, i) => g.classList.toggle("enabled",
      scrubbing === null && enabled.has(i)));
    $("clock").textContent = Number(clock.toFixed(6)).toString();
    const unexplored = state >= MODEL.expanded;
    if (scrubbing !== null) {
      $("status").textContent = "the run at t = " + scrubbing.toFixed(3) + " s" +
        (MODEL.live ? "" : " (Reset returns to the token game)");
      $("undo").disabled = true;
      return;
    }
    $("status").textContent = "state " + state + " of " + MODEL.states.length +
      (MODEL.complete ? "" : " (the state space was cut at " + MODEL.states.length +
        " states)") + "; enabled: " + (enabled.size ? listed([...enabled].map((i) =>
        transitions[i].name)) : (unexplored ? "not explored" : "none (dead)"));
    $("undo").disabled = history.length === 0;
  }

  function listed(names) {
    return names.length <= 20 ? names.join(", ") :
      names.slice(0, 20).join(", ") + ", \u2026 (" + names.length + " in all)";
  }

  function fire(edge) {
    history.push([state, clock]);
    state = edge[2];
    if (edge[3] !== null) clock += edge[3];
    render();
  }

  function choose(edges) {
    if (edges.length === 1) { fire(edges[0]); return; }
    const box = $("choices");
    box.textContent = "choose a binding of " + transitions[edges[0][0]].name + ": ";
    for (const e of edges) {
      const b = document.createElement("button");
      b.textContent = e[1] || "(no variables)";
      b.addEventListener("click", () => fire(e));
      box.appendChild(b);
    }
  }

  function clicked(index) {
    if (scrubbing !== null) return;
    const edges = edgesOf(state).filter((e) => e[0] === index);
    if (edges.length) choose(edges);
  }

  $("undo").addEventListener("click", () => {
    if (!history.length) return;
    [state, clock] = history.pop();
    render();
  });
  $("reset").addEventListener("click", () => {
    state = 0; clock = 0; history = []; scrubbing = null; traceStep = 0;
    if (MODEL.run) $("scrub").value = 0;
    render(); if (MODEL.trace) traceLabel();
  });
  $("send").addEventListener("click", () => {
    const name = $("event").value.trim();
    const edges = edgesOf(state).filter((e) => transitions[e[0]].event === name);
    if (!edges.length) { $("note").textContent = "no transition on event '" + name +
      "' is enabled now"; return; }
    $("note").textContent = "";
    choose(edges);
  });

  // ------------------------------------------------------------ a trace
  function traceLabel() {
    const t = MODEL.trace;
    $("trace-step").textContent = "step " + traceStep + " of " + t.steps.length +
      (traceStep ? ": " + t.steps[traceStep - 1] : " (start)");
  }
  if (MODEL.trace) {
    $("trace").hidden = false;
    $("trace-name").textContent = MODEL.trace.name;
    const go = (k) => {
      traceStep = Math.max(0, Math.min(MODEL.trace.steps.length, k));
      state = MODEL.trace.path[traceStep]; history = []; scrubbing = null;
      render(); traceLabel();
    };
    $("trace-start").addEventListener("click", () => go(0));
    $("trace-prev").addEventListener("click", () => go(traceStep - 1));
    $("trace-next").addEventListener("click", () => go(traceStep + 1));
    traceLabel();
  }

  // ------------------------------------------------------------ a TPN run
  let cursor = null, sx = (t) => t;
  function drawTimeline(run) {
    const line = $("timeline");
    while (line.firstChild) line.removeChild(line.firstChild);
    const w = 900, rows = run.components.length, h = 20 + 22 * rows;
    line.setAttribute("viewBox", "0 0 " + (w + 120) + " " + h);
    const end = run.end || 1;
    sx = (t) => 110 + t * w / end;
    run.components.forEach((c, k) => {
      const label = el("text", { x: 2, y: 16 + 22 * k, class: "name" }, line);
      label.textContent = c;
    });
    for (const s of run.symbols) {
      const k = run.components.indexOf(s.component);
      const stop = s.end === null || s.end === undefined ? end : s.end;
      const bar = el("rect", { x: sx(s.start), y: 4 + 22 * k, width: Math.max(1.5,
        sx(stop) - sx(s.start)), height: 16, class: "bar",
        fill: s.status === "done" ? "#8bc" : (s.status === "running" ? "#ccc" : "#e88") },
        line);
      const title = el("title", {}, bar);
      title.textContent = s.primitive + " " + s.place + ": " + s.start.toFixed(3) + "-" +
        Number(stop).toFixed(3) + " s";
      if (s.end !== null && s.end !== undefined) el("line", { x1: sx(stop), x2: sx(stop),
        y1: 2 + 22 * k, y2: 22 + 22 * k, stroke: "black" }, line);
    }
    cursor = el("line", { x1: sx(0), x2: sx(0), y1: 0, y2: h, class: "cursor" }, line);
  }
  function moveCursor(t) {
    if (cursor) { cursor.setAttribute("x1", sx(t)); cursor.setAttribute("x2", sx(t)); }
  }
  if (MODEL.run) {
    const run = MODEL.run;
    $("run").hidden = false;
    drawTimeline(run);
    const scrub = $("scrub");
    scrub.max = run.end || 1;
    scrub.addEventListener("input", () => {
      const t = Number(scrub.value);
      let frame = run.frames[0];
      for (const f of run.frames) { if (f[0] <= t + 1e-9) frame = f; else break; }
      scrubbing = t;
      moveCursor(t);
      $("run-time").textContent = "t = " + t.toFixed(3) + " s";
      show(frame[1]);
      render();
    });
  }

  // ------------------------------------------------------------ live (play --view)
  if (MODEL.live) {
    $("run").hidden = false;
    $("scrub").hidden = true;
    const source = new EventSource("events" + window.location.search);  // with the token
    source.onmessage = (message) => {
      const frame = JSON.parse(message.data);
      const components = [...new Set(frame.symbols.map((s) => s.component))];
      const end = Math.max(frame.time, ...frame.symbols.map((s) => s.end || s.start), 0.001);
      drawTimeline({ components, symbols: frame.symbols.map((s) => Object.assign({}, s,
        { end: s.status === "running" ? null : s.end })), end });
      moveCursor(frame.time);
      scrubbing = frame.time;
      show(frame.marking);
      render();
      $("run-time").textContent = "t = " + frame.time.toFixed(3) + " s" +
        (frame.end ? " (the task is over)" : " (live)");
      document.body.dataset.live = frame.end ? "over" : "running";
    };
    source.addEventListener("end", () => source.close());
  }

  if (MODEL.game === false) {
    $("note").textContent = "No token game for this net: " + MODEL.reason + ".";
  } else if (!MODEL.complete) {
    $("note").textContent = "The token game covers the " + MODEL.states.length +
      " states petrikit explored (" + MODEL.reason + "); beyond them nothing is enabled.";
  }
  render();
  window.petrikitReady = true;
})();
