// dpbench site: sortable tables and the run animation; plain JavaScript, no library.
"use strict";
(function () {
  // Sorting: numeric columns by data-v as numbers, text columns by data-v as text; a cell with
  // data-missing sorts last in both directions; ties keep their current order (stable sort).
  function sortTable(table, index, th) {
    var dir = th.getAttribute("aria-sort") === "ascending" ? "descending" : "ascending";
    var heads = table.tHead.rows[0].cells;
    for (var h = 0; h < heads.length; h++) heads[h].removeAttribute("aria-sort");
    th.setAttribute("aria-sort", dir);
    var numeric = th.getAttribute("data-type") === "num";
    var body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (a, b) {
      var x = a.cells[index], y = b.cells[index];
      var mx = x.hasAttribute("data-missing"), my = y.hasAttribute("data-missing");
      if (mx || my) return mx === my ? 0 : (mx ? 1 : -1);
      var vx = x.getAttribute("data-v"), vy = y.getAttribute("data-v");
      var c = numeric ? parseFloat(vx) - parseFloat(vy) : vx.localeCompare(vy);
      return dir === "ascending" ? c : -c;
    });
    rows.forEach(function (r) { body.appendChild(r); });
  }
  document.querySelectorAll("table.sortable").forEach(function (table) {
    var heads = table.tHead.rows[0].cells;
    Array.prototype.forEach.call(heads, function (th, i) {
      var b = document.createElement("button");
      b.type = "button";
      b.textContent = th.textContent;
      th.textContent = "";
      th.appendChild(b);
      b.addEventListener("click", function () { sortTable(table, i, th); });
    });
  });

  // Animation of the nominal run from the embedded trace.
  var data = document.getElementById("trace-data");
  var svg = document.getElementById("pendulum");
  if (!data || !svg) return;
  var tr = JSON.parse(data.textContent);
  var n = tr.t.length;
  var scale = 130 / (tr.l1 + tr.l2);
  var cx = 150, cy = 150;
  var link1 = document.getElementById("link1"), link2 = document.getElementById("link2");
  var elbow = document.getElementById("elbow"), tip = document.getElementById("tip");
  var torque = document.getElementById("torque");
  var ring = document.getElementById("torque-scale");
  var clock = document.getElementById("clock");
  var slider = document.getElementById("scrub");
  var play = document.getElementById("play");
  var speed = document.getElementById("speed");
  var readout = document.getElementById("readout");
  var k = 0, playing = false, simTime = tr.t[0], last = null;
  function draw(i) {
    k = i;
    var q1 = tr.q1[i], q2 = tr.q2[i];
    // q = 0 hangs down; SVG y grows downwards
    var ex = cx + scale * tr.l1 * Math.sin(q1), ey = cy + scale * tr.l1 * Math.cos(q1);
    var tx = ex + scale * tr.l2 * Math.sin(q1 + q2), ty = ey + scale * tr.l2 * Math.cos(q1 + q2);
    link1.setAttribute("x2", ex.toFixed(2)); link1.setAttribute("y2", ey.toFixed(2));
    link2.setAttribute("x1", ex.toFixed(2)); link2.setAttribute("y1", ey.toFixed(2));
    link2.setAttribute("x2", tx.toFixed(2)); link2.setAttribute("y2", ty.toFixed(2));
    elbow.setAttribute("cx", ex.toFixed(2)); elbow.setAttribute("cy", ey.toFixed(2));
    tip.setAttribute("cx", tx.toFixed(2)); tip.setAttribute("cy", ty.toFixed(2));
    var u = tr.u[i];
    var frac = Math.max(-1, Math.min(1, u / tr.umax));
    var jx = tr.joint === 1 ? cx : ex, jy = tr.joint === 1 ? cy : ey;
    // an arc around the actuated joint, its sweep proportional to the torque (counter-clockwise positive)
    var r = 24, a = frac * Math.PI * 0.999;
    ring.setAttribute("cx", jx.toFixed(2)); ring.setAttribute("cy", jy.toFixed(2));
    var x0 = jx + r, y0 = jy, x1 = jx + r * Math.cos(a), y1 = jy - r * Math.sin(a);
    torque.setAttribute("d", "M " + x0.toFixed(2) + " " + y0.toFixed(2) + " A " + r + " " + r + " 0 0 " +
      (a > 0 ? 0 : 1) + " " + x1.toFixed(2) + " " + y1.toFixed(2));
    var resetting = tr.reset && tr.reset[i] === 1;
    svg.classList.toggle("resetting", !!resetting);
    clock.textContent = "t = " + tr.t[i].toFixed(2) + " s" + (resetting ? " (reset)" : "");
    svg.setAttribute("data-t", String(tr.t[i]));
    svg.setAttribute("data-q1", String(q1));
    svg.setAttribute("data-q2", String(q2));
    readout.textContent = "q1 = " + q1.toFixed(3) + " rad, q2 = " + q2.toFixed(3) + " rad, τ = " + u.toFixed(2) + " N·m";
    slider.value = String(i);
  }
  function frameAt(t) {
    var lo = 0, hi = n - 1;
    while (lo < hi) { var mid = (lo + hi + 1) >> 1; if (tr.t[mid] <= t) lo = mid; else hi = mid - 1; }
    return lo;
  }
  function tick(now) {
    if (!playing) return;
    if (last !== null) simTime += (now - last) / 1000 * parseFloat(speed.value);
    last = now;
    if (simTime >= tr.t[n - 1]) { simTime = tr.t[n - 1]; draw(n - 1); stop(); return; }
    draw(frameAt(simTime));
    requestAnimationFrame(tick);
  }
  function stop() { playing = false; last = null; play.textContent = "Play"; }
  play.addEventListener("click", function () {
    if (playing) { stop(); return; }
    if (k >= n - 1) { simTime = tr.t[0]; }
    playing = true; play.textContent = "Pause"; last = null;
    requestAnimationFrame(tick);
  });
  slider.max = String(n - 1);
  slider.addEventListener("input", function () {
    var i = parseInt(slider.value, 10);
    simTime = tr.t[i];
    draw(i);
  });
  draw(0);
})();
