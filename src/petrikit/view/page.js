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

  // ------------------------------------------------------------ the drawing
  // every position and every arc's path come from petrikit's layered layout (Python),
  // the same drawing as the notebook picture
  const R = 16, BAR_W = 28, BAR_H = 10, GAP = 3;
  const started = performance.now();
  const [width, height] = MODEL.size;
  const net = $("net");
  net.setAttribute("viewBox", [0, 0, width, height].join(" "));
  const defs = el("defs", {}, net);
  const marker = el("marker", { id: "arrow", viewBox: "0 0 10 10", refX: 10, refY: 5,
    markerWidth: 7, markerHeight: 7, orient: "auto-start-reverse" }, defs);
  el("path", { d: "M0,0 L10,5 L0,10 z", fill: "#666" }, marker);

  // zoom with the wheel, pan by dragging
  let view = [0, 0, width, height], drag = null;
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

  const arcLayer = el("g", {}, net), labelLayer = el("g", {}, net),
    nodeLayer = el("g", {}, net);
  for (const a of MODEL.arcs) {
    const line = el("polyline", { points: a.route.map((p) => p.join(",")).join(" "),
      class: "arc " + a.kind }, arcLayer);
    const [x2, y2] = a.route[a.route.length - 1];
    if (a.kind !== "inhibitor") line.setAttribute("marker-end", "url(#arrow)");
    else el("circle", { cx: x2, cy: y2, r: 4, fill: "white", stroke: "#666" }, arcLayer);
    if (a.label) {
      const [x, y] = a.label_at;          // half way along the arc (Python's layout)
      const label = el("text", { x, y: y + 4, "text-anchor": "middle", class: "label" },
        labelLayer);
      label.textContent = a.label;
    }
  }
  const placeTokens = [], placeGroups = [], transitionGroups = [];
  places.forEach((p) => {
    const [x, y] = p.at;
    const g = el("g", { class: "place", "data-name": p.name }, nodeLayer);
    el("circle", { cx: x, cy: y, r: R }, g);
    const tokens = el("text", { x, y: y + 4, "text-anchor": "middle", class: "tokens" }, g);
    const title = el("title", {}, g);
    const name = el("text", { x: x + R + GAP, y: y + 4, class: "name" }, g);
    name.textContent = p.name;
    placeTokens.push([tokens, title]);
    placeGroups.push(g);
  });
  transitions.forEach((t, i) => {
    const [x, y] = t.at;
    const kind = t.kind === "after" ? " timed" : (t.kind === "on" ? " event" : "");
    const g = el("g", { class: "transition" + kind, "data-name": t.name }, nodeLayer);
    el("rect", { x: x - BAR_W / 2, y: y - BAR_H / 2, width: BAR_W, height: BAR_H }, g);
    const title = el("title", {}, g);
    title.textContent = t.name + (t.kind === "after" ? " (after " + t.delay + ")" :
      t.kind === "on" ? " (on " + t.event + ")" : "");
    const name = el("text", { x: x + BAR_W / 2 + GAP, y: y + 4, class: "name" }, g);
    name.textContent = t.name;
    g.addEventListener("click", () => clicked(i));
    transitionGroups.push(g);
  });
  window.petrikitLayoutMs = performance.now() - started;

  // ------------------------------------------------------------ the token game
  function edgesOf(s) { return s < MODEL.edges.length ? MODEL.edges[s] : []; }
  // an edge is [transition, target] or [transition, target, binding text, delay]
  const targetOf = (e) => e[1], bindingOf = (e) => e[2] || "",
    delayOf = (e) => (e.length > 3 && e[3] !== null ? e[3] : null);

  // A state is stored as its breadth-first parent and the places that differ from the
  // parent's marking: rebuild it by walking up to a state already rebuilt.
  const rebuilt = new Map();
  function markingAt(s) {
    const chain = [];
    let k = s;
    while (k >= 0 && !rebuilt.has(k)) { chain.push(k); k = MODEL.states[k][0]; }
    let marking = k >= 0 ? rebuilt.get(k) : {};
    for (let i = chain.length - 1; i >= 0; i--) {
      marking = Object.assign({}, marking);
      for (const [place, value] of MODEL.states[chain[i]][1]) {
        if (value === "") delete marking[places[place].name];
        else marking[places[place].name] = value;
      }
      rebuilt.set(chain[i], marking);
    }
    return marking;
  }
  // a place's value is its tokens as text, or [text, count] when too long for its circle
  const textOf = (entry) => (Array.isArray(entry) ? entry[0] : entry || "");

  function show(marking) {
    const vector = [];
    places.forEach((p, i) => {
      const entry = marking[p.name], text = textOf(entry);
      const [tokens, title] = placeTokens[i];
      // what fits in the circle: the tokens when short, else how many (all in the tooltip)
      tokens.textContent = Array.isArray(entry) ? String(entry[1]) : text;
      title.textContent = p.name + (p.info ? " \u2014 " + p.info : "") + ": " +
        (text || "empty");
      placeGroups[i].setAttribute("data-tokens", text);
      vector.push(p.plain ? Number(text || 0) : (text ? "{" + text + "}" : "{}"));
    });
    if (places.length <= 60) {
      $("marking").textContent = "[" + vector.join(", ") + "]";
    } else {
      const marked = places.filter((p) => marking[p.name]).map((p) => p.name +
        (p.plain && marking[p.name] === "1" ? "" : ": " + textOf(marking[p.name])));
      $("marking").textContent = marked.length + " marked places: " +
        marked.slice(0, 30).join(", ") + (marked.length > 30 ? ", \u2026" : "");
    }
  }

  function render() {
    $("choices").textContent = "";
    if (scrubbing === null) show(markingAt(state));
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
    state = targetOf(edge);
    if (delayOf(edge) !== null) clock += delayOf(edge);
    render();
  }

  function choose(edges) {
    if (edges.length === 1) { fire(edges[0]); return; }
    const box = $("choices");
    box.textContent = "choose a binding of " + transitions[edges[0][0]].name + ": ";
    for (const e of edges) {
      const b = document.createElement("button");
      b.textContent = bindingOf(e) || "(no variables)";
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
