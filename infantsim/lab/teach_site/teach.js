// infantsim teaching page: everything from the page's own data; nothing is fetched.
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("data").textContent);
  var $ = function (id) { return document.getElementById(id); };
  var KEY = "infantsim:" + D.paradigm + ":";
  // Okabe & Ito's colour-blind-safe palette; every bar is also labelled in words
  var COLOURS = { prediction: "#E69F00", class: "#CC79A7", model: "#0072B2", published: "#009E73" };
  var LINES = ["#0072B2", "#D55E00", "#009E73", "#CC79A7"], DASHES = ["", "8 4", "2 3", "10 3 2 3"];
  var LABELS = { prediction: "your prediction", class: "the class", model: "the model", published: "published infants" };
  var ages = D.ages, values = D.values;

  function words(s) { return String(s).replace(/_/g, " "); }
  function num(x) { return (Math.round(x * 100) / 100).toFixed(2); }
  function store(k, v) { try { localStorage.setItem(KEY + k, v); } catch (e) { /* private mode */ } }
  function load(k) { try { return localStorage.getItem(KEY + k); } catch (e) { return null; } }

  // controls
  var cond = $("condition"), age = $("age"), exp = $("experience"), step = $("step");
  D.conditions.forEach(function (c) {
    var o = document.createElement("option"); o.value = c; o.textContent = words(c); cond.appendChild(o);
  });
  age.max = Math.max(0, ages.length - 1);
  age.value = 0;                       // a range's own default is its midpoint
  exp.max = Math.max(0, values.length - 1);
  $("setting-name").textContent = words(D.setting);
  var one = values.indexOf(1);
  exp.value = one >= 0 ? one : 0;
  if (ages.length < 2) { age.disabled = true; }

  function readHash() {
    var h = new URLSearchParams(location.hash.slice(1));
    if (D.conditions.indexOf(h.get("condition")) >= 0) { cond.value = h.get("condition"); }
    var a = ages.indexOf(parseFloat(h.get("age"))); if (a >= 0) { age.value = a; }
    var v = values.indexOf(parseFloat(h.get(D.setting))); if (v >= 0) { exp.value = v; }
  }
  function state() {
    return { condition: cond.value, age: ages[+age.value], value: values[+exp.value] };
  }
  function cell(c, a, v) {
    for (var i = 0; i < D.cells.length; i++) {
      var x = D.cells[i];
      if (x.condition === c && x.age === a && x.value === v) { return x; }
    }
    return null;
  }
  function published(c, a, v) {       // the published means teach matched to this cell
    var m = cell(c, a, v);
    return m ? m.published : [];
  }

  // predictions, kept in the browser
  var inputs = {};
  D.conditions.forEach(function (c) {
    var wrap = document.createElement("p");
    var lab = document.createElement("label");
    lab.htmlFor = "predict-" + c; lab.textContent = words(c) + ": ";
    var inp = document.createElement("input");
    inp.type = "number"; inp.id = "predict-" + c; inp.step = "any";
    if (D.low !== null) { inp.min = D.low; }
    if (D.high !== null) { inp.max = D.high; }
    var saved = load("prediction:" + c); if (saved !== null) { inp.value = saved; }
    inp.addEventListener("input", function () { store("prediction:" + c, inp.value); update(); });
    wrap.appendChild(lab); wrap.appendChild(inp); $("prediction-inputs").appendChild(wrap);
    inputs[c] = inp;
  });
  function prediction(c) { var v = parseFloat(inputs[c].value); return isNaN(v) ? null : v; }

  // the trial, frame by frame
  step.max = Math.max(0, D.frames.length - 1);
  step.value = 0;
  function showFrame() {
    if (!D.frames.length) { $("trial").hidden = true; $("belief").hidden = true; return; }
    $("frame").src = D.frames[+step.value];
    $("step-value").textContent = (+step.value + 1) + " of " + D.frames.length;
    belief(D.at[+step.value]);
  }

  // the learner's belief over the whole trial, up to the frame shown: plain SVG lines
  function belief(at) {
    var B = D.belief;
    if (!B) { $("belief").hidden = true; return; }
    // time runs from the first frame at which the learner holds a belief to the trial's end
    var T = B.values.length, first = 0;
    while (first < T - 1 && !B.values[first]) { first += 1; }   // (teach writes a row of no values as null)
    var W = 560, H = 240, left = 40, top = 14, w = W - left - 170, h = H - top - 34;
    var x = function (k) { return left + (T - 1 > first ? (k - first) / (T - 1 - first) : 0) * w; };
    var y = function (v) { return top + (1 - v) * h; };
    var out = ['<svg viewBox="0 0 ' + W + ' ' + H + '" font-size="15">'];
    [0, 0.5, 1].forEach(function (v) {
      out.push('<line x1="' + left + '" x2="' + (left + w) + '" y1="' + y(v) + '" y2="' + y(v) + '" stroke="#ccc"/>');
      out.push('<text x="' + (left - 6) + '" y="' + (y(v) + 4) + '" text-anchor="end">' + v + '</text>');
    });
    out.push('<text x="' + left + '" y="' + (H - 6) + '">its first belief</text>');
    out.push('<text x="' + (left + w) + '" y="' + (H - 6) + '" text-anchor="end">the trial\u2019s end</text>');
    var now = B.values[at], said = [];
    B.labels.forEach(function (lab, j) {
      var d = "", pen = false, last = null;
      for (var k = first; k <= at; k++) {
        var v = B.values[k] ? B.values[k][j] : null;
        if (v === null || v === undefined) { pen = false; continue; }
        d += (pen ? "L" : "M") + x(k).toFixed(1) + " " + y(v).toFixed(1); pen = true; last = [x(k), y(v)];
      }
      if (d) {
        out.push('<path class="belief-line" d="' + d + '" fill="none" stroke="' + LINES[j % 4] + '" stroke-width="3" stroke-dasharray="' + DASHES[j % 4] + '"/>');
        // its latest point, so that a belief of one frame shows too
        out.push('<circle cx="' + last[0].toFixed(1) + '" cy="' + last[1].toFixed(1) + '" r="4" fill="' + LINES[j % 4] + '"/>');
      }
      var v = now ? now[j] : null;
      out.push('<line x1="' + (left + w + 12) + '" x2="' + (left + w + 40) + '" y1="' + (top + 8 + 22 * j) + '" y2="' + (top + 8 + 22 * j) +
               '" stroke="' + LINES[j % 4] + '" stroke-width="3" stroke-dasharray="' + DASHES[j % 4] + '"/>');
      out.push('<text x="' + (left + w + 46) + '" y="' + (top + 12 + 22 * j) + '">' + lab + (v !== null && v !== undefined ? " " + num(v) : "") + '</text>');
      if (v !== null && v !== undefined) { said.push(lab + " " + num(v)); }
    });
    if (at >= first) {
      out.push('<line x1="' + x(at) + '" x2="' + x(at) + '" y1="' + top + '" y2="' + (top + h) + '" stroke="#111" stroke-dasharray="3 3"/>');
    }
    out.push("</svg>");
    $("belief-title").textContent = "The learner's belief: " + B.title;
    $("belief-chart").innerHTML = out.join("");
    $("belief-now").textContent = said.length ? "At this frame: " + said.join(", ") + "." :
      "At this frame the learner holds no belief yet (it is watching or acting).";
  }
  $("prev").addEventListener("click", function () { step.value = Math.max(0, +step.value - 1); showFrame(); });
  $("next").addEventListener("click", function () { step.value = Math.min(+step.max, +step.value + 1); showFrame(); });
  step.addEventListener("input", showFrame);

  // the comparison chart: plain SVG
  function chart(s) {
    var series = ["prediction", "class", "model", "published"];
    var rows = D.conditions.map(function (c) {
      var m = cell(c, s.age, s.value), pub = published(c, s.age, s.value);
      var cls = pool(s.age);
      return { c: c, prediction: prediction(c), class: cls[c] ? cls[c].mean : null,
               model: m ? m.mean : null, low: m && m.mean !== null ? m.low : null,
               high: m && m.mean !== null ? m.high : null,
               published: pub.length ? pub[0].value : null,
               pubLow: pub.length ? pub[0].low : null, pubHigh: pub.length ? pub[0].high : null };
    });
    var all = [];
    rows.forEach(function (r) { series.forEach(function (k) { if (r[k] !== null) { all.push(r[k]); } });
      if (r.high !== null) { all.push(r.high, r.low); }
      if (r.pubHigh !== null) { all.push(r.pubHigh, r.pubLow); } });
    var lo = D.low !== null ? D.low : Math.min.apply(null, all.concat([0]));
    var hi = D.high !== null ? D.high : Math.max.apply(null, all.concat([1]));
    if (hi <= lo) { hi = lo + 1; }
    // a row per condition: its name, then a bar per series from zero (or the range's end)
    var W = 620, ROW = 30 + series.length * 24, H = 40 + rows.length * ROW, left = 10, width = W - left - 250;
    var x = function (v) { return left + (v - lo) / (hi - lo) * width; };
    var base = Math.min(Math.max(0, lo), hi);
    var out = ['<svg viewBox="0 0 ' + W + ' ' + H + '" font-size="16">'];
    out.push('<line x1="' + x(base) + '" y1="28" x2="' + x(base) + '" y2="' + (H - 6) + '" stroke="#666"/>');
    out.push('<text x="' + x(lo) + '" y="20" text-anchor="start">' + num(lo) + '</text>');
    out.push('<text x="' + x(hi) + '" y="20" text-anchor="end">' + num(hi) + '</text>');
    rows.forEach(function (r, i) {
      var y0 = 36 + i * ROW;
      out.push('<text x="0" y="' + (y0 + 14) + '" font-weight="bold">' + words(r.c) + '</text>');
      series.forEach(function (k, j) {
        if (r[k] === null) { return; }
        var y = y0 + 22 + j * 24;
        out.push('<rect x="' + Math.min(x(base), x(r[k])) + '" y="' + y + '" width="' + Math.max(1, Math.abs(x(r[k]) - x(base))) +
                 '" height="16" fill="' + COLOURS[k] + '" stroke="#111" stroke-width="1"><title>' + LABELS[k] + ': ' + num(r[k]) + '</title></rect>');
        var lo95 = k === "model" ? r.low : k === "published" ? r.pubLow : null;
        var hi95 = k === "model" ? r.high : k === "published" ? r.pubHigh : null;
        if (lo95 !== null && hi95 !== null) {      // the 95% interval, with end ticks
          out.push('<path d="M' + x(lo95) + ' ' + (y + 2) + 'v12M' + x(lo95) + ' ' + (y + 8) + 'H' + x(hi95) +
                   'M' + x(hi95) + ' ' + (y + 2) + 'v12" stroke="#111" stroke-width="2" fill="none"/>');
        }
        out.push('<text x="' + (left + width + 8) + '" y="' + (y + 13) + '" font-size="14">' + LABELS[k] + ' ' + num(r[k]) +
                 (lo95 !== null && hi95 !== null ? ' [' + num(lo95) + ', ' + num(hi95) + ']' : '') + '</text>');
      });
    });
    out.push("</svg>");
    $("chart").innerHTML = out.join("");
  }

  function update() {
    var s = state(), m = cell(s.condition, s.age, s.value);
    $("age-value").textContent = s.age;
    $("experience-value").textContent = s.value;
    $("model-value").textContent = !m ? "not in the grid" : m.mean === null ? "no value (N = 0)" :
      num(m.mean) + " [" + num(m.low) + ", " + num(m.high) + "], N = " + m.n;
    $("grid-note").textContent = "Precomputed by infantsim teach: " + D.n + " simulated infants per cell, seed " + D.seed +
      "; the mean of " + words(D.measure) + " with its 95% interval.";
    $("command").textContent = D.commands[String(s.value)] || "";
    var h = "condition=" + encodeURIComponent(s.condition) + "&age=" + s.age + "&" + D.setting + "=" + s.value;
    if (location.hash.slice(1) !== h) { history.replaceState(null, "", "#" + h); }
    chart(s);
    var p = prediction(s.condition), pub = published(s.condition, s.age, s.value), text = "";
    if (m && m.mean !== null && m.low !== null && m.high !== null) {
      text = "For " + words(s.condition) + " at " + s.age + " months the simulated infants give " + num(m.mean) +
        " (95% interval " + num(m.low) + " to " + num(m.high) + ").";
      if (p !== null) {
        text += p >= m.low && p <= m.high ? " Your prediction (" + num(p) + ") is inside it: the model agrees with you." :
          " Your prediction (" + num(p) + ") is outside it: the model's infants behave " + (p < m.low ? "above" : "below") + " what you expected.";
      }
      if (pub.length) {
        var q = pub[0], within = q.value >= m.low && q.value <= m.high;
        text += " The published infants: " + num(q.value) + (q.low !== null ? " [" + num(q.low) + ", " + num(q.high) + "]" : "") +
          " (" + q.source + (q.low !== null ? "" : "; no interval published") + "); the model's interval " + (within ? "holds" : "misses") + " it.";
      }
    } else if (m && m.mean !== null) {      // one infant, or no spread to give an interval
      text = "For " + words(s.condition) + " at " + s.age + " months the simulated infants give " + num(m.mean) +
        " (N = " + m.n + ", no interval): nothing to set a prediction against.";
    }
    $("verdict").textContent = text;
    classSummary();
  }

  // class mode: export one's predictions, pool the class's files
  $("student").value = load("student") || "";
  $("student").addEventListener("input", function () { store("student", $("student").value); });
  // a row: paradigm,condition,age_months,prediction,student (the name last: it may hold a comma)
  $("export").addEventListener("click", function () {
    var s = state(), lines = ["paradigm,condition,age_months,prediction,student"];
    var who = ($("student").value || "anonymous").replace(/[\r\n]+/g, " ");
    D.conditions.forEach(function (c) {
      var p = prediction(c);
      if (p !== null) { lines.push([D.paradigm, c, s.age, p, who].join(",")); }
    });
    var a = document.createElement("a");
    a.href = "data:text/csv;charset=utf-8," + encodeURIComponent(lines.join("\n") + "\n");
    a.download = D.paradigm + "_predictions.csv";
    document.body.appendChild(a); a.click(); a.remove();
  });
  var classRows = [];
  function read(texts) {
    var rows = [], files = 0;
    texts.forEach(function (t) {
      files += 1;
      t.split(/\r?\n/).slice(1).forEach(function (line) {
        var f = line.split(","); if (f.length < 5) { return; }
        var v = parseFloat(f[3]), a = parseFloat(f[2]);
        if (f[0] !== D.paradigm || D.conditions.indexOf(f[1]) < 0 || isNaN(v) || isNaN(a)) { return; }
        rows.push({ condition: f[1], age: a, value: v, student: f.slice(4).join(",") });
      });
    });
    return { rows: rows, files: files };
  }
  function pool(age) {             // the class's mean per condition at this age
    var sums = {};
    classRows.forEach(function (r) {
      if (r.age !== age) { return; }
      sums[r.condition] = sums[r.condition] || { total: 0, n: 0 };
      sums[r.condition].total += r.value; sums[r.condition].n += 1;
    });
    var out = {};
    Object.keys(sums).forEach(function (c) { out[c] = { mean: sums[c].total / sums[c].n, n: sums[c].n }; });
    return out;
  }
  function classSummary() {
    if (!classRows.length && !pooledFiles) { return; }
    var s = state(), means = pool(s.age), students = {};
    classRows.forEach(function (r) { students[r.student] = 1; });
    $("class-summary").textContent = "Pooled " + pooledFiles + " files (" + Object.keys(students).length +
      " students), at " + s.age + " months: " + (D.conditions.filter(function (c) { return means[c]; }).map(function (c) {
        return words(c) + " " + num(means[c].mean) + " (n = " + means[c].n + ")"; }).join("; ") || "no predictions at this age") + ".";
  }
  var pooledFiles = 0;
  function poolFiles(files) {
    Promise.all(files.map(function (f) { return f.text(); })).then(function (texts) {
      var got = read(texts); classRows = got.rows; pooledFiles = got.files;
      update();
    });
  }
  $("class-files").addEventListener("change", function (ev) {
    poolFiles(Array.prototype.slice.call(ev.target.files));
  });
  // files dropped anywhere on the class section pool as chosen ones do
  var zone = $("class");
  zone.addEventListener("dragover", function (ev) { ev.preventDefault(); zone.classList.add("dropping"); });
  zone.addEventListener("dragleave", function () { zone.classList.remove("dropping"); });
  zone.addEventListener("drop", function (ev) {
    ev.preventDefault(); zone.classList.remove("dropping");
    poolFiles(Array.prototype.slice.call(ev.dataTransfer.files));
  });

  [cond, age, exp].forEach(function (el) { el.addEventListener("input", update); el.addEventListener("change", update); });
  window.addEventListener("hashchange", function () { readHash(); update(); });
  readHash(); showFrame(); update();
})();
