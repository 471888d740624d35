// The report pages' behaviour, inline, with no library and no network: sortable tables,
// hover values on chart marks, and the tradeoff study's image viewer (a chart's points and
// the table's rows select a setting; its image, the reference and the FLIP map are shown
// side by side or under a slider; the selection is kept in the address's #fragment).
"use strict";
(function () {
  // A cell's value for sorting: its first number (so "0.83 [0.8–0.9]", "12%" and "4.1×"
  // sort as numbers), else its text; dashes and blanks sort last.
  function key(cell) {
    const t = cell.textContent.trim();
    if (t === "" || t === "–" || t === "-") return { blank: true };
    const m = t.replace(/,/g, "").match(/[-+]?\d*\.?\d+(?:e[-+]?\d+)?/i);
    return m && /^[^A-Za-z]*[-+]?\d/.test(t) ? { num: parseFloat(m[0]) } : { text: t.toLowerCase() };
  }
  function compare(a, b) {
    if (a.blank || b.blank) return (a.blank ? 1 : 0) - (b.blank ? 1 : 0);
    if (a.num !== undefined && b.num !== undefined) return a.num - b.num;
    const x = a.num !== undefined ? String(a.num) : a.text, y = b.num !== undefined ? String(b.num) : b.text;
    // Numbers inside text count as numbers: spp=4 before spp=16.
    return x.localeCompare(y, "en", { numeric: true });
  }
  function sortable(table) {
    const heads = table.querySelectorAll("thead th");
    heads.forEach(function (th, col) {
      th.addEventListener("click", function () {
        const up = th.getAttribute("aria-sort") !== "ascending";
        heads.forEach(function (h) { h.removeAttribute("aria-sort"); });
        th.setAttribute("aria-sort", up ? "ascending" : "descending");
        const body = table.tBodies[0];
        const rows = Array.from(body.rows);
        rows.forEach(function (r, i) { r.dataset.order = r.dataset.order || String(i); });
        rows.sort(function (a, b) {
          const ca = a.cells[col], cb = b.cells[col];
          if (!ca || !cb) return (ca ? 0 : 1) - (cb ? 0 : 1);
          const ka = key(ca), kb = key(cb);
          const c = compare(ka, kb);
          if (ka.blank || kb.blank) return c;
          return (up ? c : -c) || (a.dataset.order - b.dataset.order);
        });
        rows.forEach(function (r) { body.appendChild(r); });
      });
    });
  }

  // Hover values: a chart mark's <title> shown at once beside the pointer.
  const tip = document.createElement("div");
  tip.id = "tip";
  document.body.appendChild(tip);
  function showTip(ev, text) {
    tip.textContent = text;
    tip.style.display = "block";
    tip.style.left = Math.min(ev.clientX + 14, window.innerWidth - tip.offsetWidth - 4) + "px";
    tip.style.top = Math.max(ev.clientY - tip.offsetHeight - 10, 4) + "px";
  }
  document.addEventListener("mouseover", function (ev) {
    const mark = ev.target.closest && ev.target.closest(".mark");
    if (!mark) { tip.style.display = "none"; return; }
    const title = mark.querySelector("title");
    if (title) showTip(ev, title.textContent);
  });
  document.addEventListener("mousemove", function (ev) {
    if (tip.style.display === "block" && ev.target.closest && ev.target.closest(".mark")) {
      showTip(ev, tip.textContent);
    }
  });

  function fmt(v, digits) { return typeof v === "number" ? v.toPrecision(digits) : String(v); }

  // One tradeoff viewer: the section's chart marks and table rows pick its point.
  function viewer(section) {
    const data = JSON.parse(section.querySelector("script.viewer-data").textContent);
    const byKey = new Map(data.points.map(function (p) { return [p.key, p]; }));
    const box = section.querySelector(".viewer");
    const q = function (s) { return box.querySelector(s); };
    const marks = Array.from(section.querySelectorAll(".mark[data-key]")).filter(function (m) { return byKey.has(m.dataset.key); });
    const rows = [];
    section.querySelectorAll("table tbody tr").forEach(function (tr) {
      const code = tr.cells[0] && tr.cells[0].querySelector("code");
      if (code && byKey.has(code.textContent)) { tr.dataset.key = code.textContent; tr.classList.add("selectable"); rows.push(tr); }
    });
    let selected = null;
    function show(p) {
      q(".info").innerHTML = "";
      const b = document.createElement("b");
      b.textContent = p.key;
      q(".info").appendChild(b);
      q(".info").appendChild(document.createTextNode(
        "  time " + fmt(p.time, 3) + " s · rays " + p.rays.toLocaleString("en") + " · FLIP " + fmt(p.flip, 4) +
        " · RMSE " + fmt(p.rmse, 3) + " · mean rel. error " + fmt(p.rel, 3) + (p.floor ? " · at the noise floor" : "")));
      box.querySelectorAll("img.test").forEach(function (i) { i.src = p.image; i.alt = p.key; });
      q("img.flip").src = p.flip_image;
      box.dataset.shown = p.key;
    }
    function select(p, keepHash) {
      selected = p;
      show(p);
      marks.forEach(function (m) { m.classList.toggle("selected", m.dataset.key === p.key); });
      rows.forEach(function (r) { r.classList.toggle("selected", r.dataset.key === p.key); });
      if (!keepHash) history.replaceState(null, "", "#" + encodeURIComponent(data.scene + ":" + p.key));
    }
    marks.forEach(function (m) {
      m.addEventListener("click", function () { select(byKey.get(m.dataset.key)); });
      m.addEventListener("mouseenter", function () { show(byKey.get(m.dataset.key)); });
      m.addEventListener("mouseleave", function () { if (selected) show(selected); });
    });
    rows.forEach(function (r) { r.addEventListener("click", function () { select(byKey.get(r.dataset.key)); }); });
    box.querySelectorAll(".modes button").forEach(function (btn) {
      btn.addEventListener("click", function () {
        box.querySelectorAll(".modes button").forEach(function (b) { b.classList.toggle("on", b === btn); });
        q(".panels").hidden = btn.dataset.mode !== "side";
        q(".slider").hidden = btn.dataset.mode !== "slider";
      });
    });
    const range = q(".slider input");
    range.addEventListener("input", function () { q(".slider .over").style.width = range.value + "%"; });
    return {
      scene: data.scene,
      pick: function (k, keepHash) { const p = byKey.get(k); if (p) { select(p, keepHash); return true; } return false; },
      first: data.points[0],
      select: select,
    };
  }

  document.querySelectorAll("table.sortable").forEach(sortable);
  const viewers = Array.from(document.querySelectorAll("section.study")).map(viewer);
  viewers.forEach(function (v) { if (v.first) v.select(v.first, true); });
  function fromHash() {
    let h;
    try { h = decodeURIComponent(location.hash.slice(1)); } catch (e) { return; } // not ours
    const at = h.indexOf(":");
    if (at < 0) return;
    const v = viewers.find(function (x) { return x.scene === h.slice(0, at); });
    if (v && v.pick(h.slice(at + 1), true)) {
      const el = document.getElementById("study-" + v.scene);
      if (el) el.scrollIntoView();
    }
  }
  fromHash();
  window.addEventListener("hashchange", fromHash);
})();
