// dss-plot's interactive figures: draws the figures embedded in a dss HTML report on <canvas>
// elements. The project's own code, no library: linear and log axes, lines, dashed lines,
// markers, heat maps with a colour bar, drag to zoom (a box), double-click to reset, and the value
// under the pointer (nearest point of a line, the cell of a heat map).
"use strict";
(function () {
  const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
    "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"];
  const VIRIDIS = [[68, 1, 84], [72, 36, 117], [65, 68, 135], [53, 95, 141], [42, 120, 142],
    [33, 145, 140], [34, 168, 132], [68, 191, 112], [122, 209, 81], [189, 223, 38], [253, 231, 37]];

  function viridis(t) {
    if (!isFinite(t)) return "rgb(225,225,225)";
    t = Math.min(1, Math.max(0, t)) * 10;
    const i = Math.min(9, Math.floor(t)), f = t - i;
    const a = VIRIDIS[i], b = VIRIDIS[i + 1];
    return "rgb(" + [0, 1, 2].map(k => Math.round(a[k] + f * (b[k] - a[k]))).join(",") + ")";
  }

  function fmt(v) {
    if (v === 0 || !isFinite(v)) return "0";
    const a = Math.abs(v);
    if (a < 1e-3 || a >= 1e5) return v.toExponential(2).replace(/\.?0+e/, "e");
    return String(Number(v.toPrecision(4)));
  }

  // Ticks of a linear range: about n steps of 1, 2 or 5 × 10^k.
  function linTicks(lo, hi, n) {
    const raw = (hi - lo) / n, p = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map(m => m * p).find(s => s >= raw) || raw;
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) {
      out.push(Math.abs(v) < 1e-9 * step ? 0 : v);
    }
    return out;
  }

  function logTicks(lo, hi) {
    const out = [];
    for (let e = Math.floor(Math.log10(lo)); e <= Math.ceil(Math.log10(hi)); e++) {
      const v = Math.pow(10, e);
      if (v >= lo && v <= hi) out.push(v);
    }
    if (out.length < 2) return linTicks(lo, hi, 4).filter(v => v > 0);
    return out;
  }

  function extent(values, log) {
    let lo = Infinity, hi = -Infinity;
    for (const v of values) {
      if (!isFinite(v) || (log && v <= 0)) continue;
      if (v < lo) lo = v;
      if (v > hi) hi = v;
    }
    if (!isFinite(lo)) return log ? [1, 10] : [0, 1];
    if (hi - lo <= 1e-12 * Math.max(Math.abs(lo), Math.abs(hi))) {
      return log ? [lo / 3, hi * 3] : [lo - 0.5, hi + 0.5];
    }
    if (log) {
      const a = Math.log10(lo), b = Math.log10(hi), h = 0.03 * (b - a);
      return [Math.pow(10, a - h), Math.pow(10, b + h)];
    }
    const h = 0.04 * (hi - lo);
    return [lo - h, hi + h];
  }

  class Panel {
    constructor(canvas, spec, info) {
      this.c = canvas;
      this.s = spec;
      this.info = info;
      this.ctx = canvas.getContext("2d");
      this.heat = spec.heatmap || null;
      this.home = this.fit();
      this.view = this.home.slice();
      this.drag = null;
      canvas.addEventListener("mousedown", e => { this.drag = [this.px(e), this.px(e)]; });
      canvas.addEventListener("mousemove", e => this.move(e));
      canvas.addEventListener("mouseup", e => this.up(e));
      canvas.addEventListener("mouseleave", () => { this.drag = null; this.draw(); });
      canvas.addEventListener("dblclick", () => { this.view = this.home.slice(); this.draw(); });
      this.draw();
    }

    fit() {
      const s = this.s;
      let xr = s.x_range, yr = s.y_range;
      if (this.heat) {
        const h = this.heat;
        xr = xr || [h.xe[0], h.xe[h.xe.length - 1]];
        yr = yr || [h.ye[0], h.ye[h.ye.length - 1]];
      }
      const xs = [], ys = [];
      for (const se of s.series) for (const p of se.points) { xs.push(p[0]); ys.push(p[1]); }
      return [xr || extent(xs, s.x_log), yr || extent(ys, s.y_log)].flat();
    }

    px(e) {
      const r = this.c.getBoundingClientRect();
      return [(e.clientX - r.left) * this.c.width / r.width, (e.clientY - r.top) * this.c.height / r.height];
    }

    box() { return { l: 78, r: this.c.width - (this.heat ? 110 : 16), t: 30, b: this.c.height - 46 }; }

    tx(v) {
      const [x0, x1] = this.view, B = this.box();
      const f = this.s.x_log ? (Math.log10(v) - Math.log10(x0)) / (Math.log10(x1) - Math.log10(x0)) : (v - x0) / (x1 - x0);
      return B.l + f * (B.r - B.l);
    }

    ty(v) {
      const y0 = this.view[2], y1 = this.view[3], B = this.box();
      const f = this.s.y_log ? (Math.log10(v) - Math.log10(y0)) / (Math.log10(y1) - Math.log10(y0)) : (v - y0) / (y1 - y0);
      return B.b - f * (B.b - B.t);
    }

    ix(p) {
      const [x0, x1] = this.view, B = this.box(), f = (p - B.l) / (B.r - B.l);
      return this.s.x_log ? Math.pow(10, Math.log10(x0) + f * (Math.log10(x1) - Math.log10(x0))) : x0 + f * (x1 - x0);
    }

    iy(p) {
      const y0 = this.view[2], y1 = this.view[3], B = this.box(), f = (B.b - p) / (B.b - B.t);
      return this.s.y_log ? Math.pow(10, Math.log10(y0) + f * (Math.log10(y1) - Math.log10(y0))) : y0 + f * (y1 - y0);
    }

    draw() {
      const g = this.ctx, s = this.s, B = this.box(), W = this.c.width, H = this.c.height;
      g.clearRect(0, 0, W, H);
      g.fillStyle = "#fff";
      g.fillRect(0, 0, W, H);
      g.fillStyle = "#000";
      g.font = "14px sans-serif";
      g.textAlign = "center";
      g.fillText(s.title, W / 2, 18, W - 20);
      // Ticks and grid.
      const [x0, x1, y0, y1] = this.view;
      const xt = s.x_log ? logTicks(x0, x1) : linTicks(x0, x1, 8);
      const yt = s.y_log ? logTicks(y0, y1) : linTicks(y0, y1, 6);
      g.strokeStyle = "#e4e4e4";
      g.lineWidth = 1;
      g.font = "12px sans-serif";
      for (const v of xt) {
        const X = this.tx(v);
        g.beginPath(); g.moveTo(X, B.t); g.lineTo(X, B.b); g.stroke();
        g.fillText(fmt(v), X, B.b + 16);
      }
      g.textAlign = "right";
      for (const v of yt) {
        const Y = this.ty(v);
        g.beginPath(); g.moveTo(B.l, Y); g.lineTo(B.r, Y); g.stroke();
        g.fillText(fmt(v), B.l - 6, Y + 4);
      }
      g.textAlign = "center";
      g.font = "13px sans-serif";
      g.fillText(s.x_label, (B.l + B.r) / 2, H - 8);
      g.save();
      g.translate(14, (B.t + B.b) / 2);
      g.rotate(-Math.PI / 2);
      g.fillText(s.y_label, 0, 0);
      g.restore();
      g.save();
      g.beginPath();
      g.rect(B.l, B.t, B.r - B.l, B.b - B.t);
      g.clip();
      if (this.heat) this.drawHeat(g);
      s.series.forEach((se, i) => this.drawSeries(g, se, i));
      for (const m of s.markers) this.drawMarker(g, m);
      g.restore();
      g.strokeStyle = "#555";
      g.strokeRect(B.l, B.t, B.r - B.l, B.b - B.t);
      this.drawLegend(g);
      if (this.heat) this.drawBar(g);
      if (this.drag) {
        const [a, b] = this.drag;
        g.strokeStyle = "rgba(0,0,0,0.6)";
        g.setLineDash([4, 3]);
        g.strokeRect(a[0], a[1], b[0] - a[0], b[1] - a[1]);
        g.setLineDash([]);
      }
      this.c.dataset.drawn = String(Number(this.c.dataset.drawn || 0) + 1);
    }

    drawSeries(g, se, i) {
      const col = PALETTE[(se.color === null ? i : se.color) % PALETTE.length];
      g.strokeStyle = col;
      g.fillStyle = col;
      g.lineWidth = 1.6;
      if (se.kind !== "markers") {
        g.setLineDash(se.dashed ? [8, 5] : []);
        g.beginPath();
        let pen = false;
        for (const p of se.points) {
          if (!isFinite(p[0]) || !isFinite(p[1]) || (this.s.x_log && p[0] <= 0) || (this.s.y_log && p[1] <= 0)) continue;
          const X = this.tx(p[0]), Y = this.ty(p[1]);
          if (pen) g.lineTo(X, Y); else { g.moveTo(X, Y); pen = true; }
        }
        g.stroke();
        g.setLineDash([]);
      }
      if (se.kind !== "line") {
        for (const p of se.points) {
          if (!isFinite(p[0]) || !isFinite(p[1])) continue;
          g.beginPath();
          g.arc(this.tx(p[0]), this.ty(p[1]), 3, 0, 2 * Math.PI);
          g.fill();
        }
      }
    }

    drawHeat(g) {
      const h = this.heat;
      for (let iy = 0; iy < h.values.length; iy++) {
        for (let ix = 0; ix < h.values[iy].length; ix++) {
          const v = h.values[iy][ix];
          const X0 = this.tx(h.xe[ix]), X1 = this.tx(h.xe[ix + 1]);
          const Y0 = this.ty(h.ye[iy]), Y1 = this.ty(h.ye[iy + 1]);
          g.fillStyle = viridis((v - h.lo) / (h.hi - h.lo));
          g.fillRect(X0, Y1, X1 - X0 + 0.5, Y0 - Y1 + 0.5);
          if (h.flags && h.flags[iy][ix]) {
            g.strokeStyle = "rgba(0,0,0,0.75)";
            g.beginPath(); g.moveTo(X0, Y0); g.lineTo(X1, Y1); g.moveTo(X0, Y1); g.lineTo(X1, Y0); g.stroke();
          }
        }
      }
    }

    drawBar(g) {
      const h = this.heat, B = this.box(), x = B.r + 14, w = 18;
      for (let k = 0; k < 100; k++) {
        g.fillStyle = viridis((k + 0.5) / 100);
        const y = B.b - (k + 1) * (B.b - B.t) / 100;
        g.fillRect(x, y, w, (B.b - B.t) / 100 + 0.5);
      }
      g.fillStyle = "#000";
      g.textAlign = "left";
      g.font = "11px sans-serif";
      for (const v of linTicks(h.lo, h.hi, 5)) {
        const y = B.b - (v - h.lo) / (h.hi - h.lo) * (B.b - B.t);
        g.fillText(fmt(v), x + w + 4, y + 4);
      }
      g.save();
      g.translate(this.c.width - 8, (B.t + B.b) / 2);
      g.rotate(-Math.PI / 2);
      g.textAlign = "center";
      g.fillText(h.color_label, 0, 0);
      g.restore();
    }

    drawMarker(g, m) {
      const B = this.box();
      g.strokeStyle = "#333";
      g.fillStyle = "#222";
      g.font = "11px sans-serif";
      g.textAlign = "left";
      if (m.vline !== undefined) {
        const X = this.tx(m.vline);
        g.setLineDash([6, 4]);
        g.beginPath(); g.moveTo(X, B.t); g.lineTo(X, B.b); g.stroke();
        g.setLineDash([]);
        g.fillText(m.label, X + 4, B.t + 12);
      } else if (m.hline !== undefined) {
        const Y = this.ty(m.hline);
        g.setLineDash([6, 4]);
        g.beginPath(); g.moveTo(B.l, Y); g.lineTo(B.r, Y); g.stroke();
        g.setLineDash([]);
        g.fillText(m.label, B.l + 4, Y - 4);
      } else {
        const X = this.tx(m.x), Y = this.ty(m.y);
        g.lineWidth = 2;
        g.beginPath(); g.moveTo(X - 5, Y - 5); g.lineTo(X + 5, Y + 5); g.moveTo(X - 5, Y + 5); g.lineTo(X + 5, Y - 5); g.stroke();
        g.lineWidth = 1;
        g.fillText(m.label, X + 8, Y - 8);
      }
    }

    drawLegend(g) {
      const items = this.s.series.map((se, i) => [se, i]).filter(([se]) => se.label);
      if (!this.s.legend || items.length === 0) return;
      const B = this.box();
      g.font = "12px sans-serif";
      const w = Math.max(...items.map(([se]) => g.measureText(se.label).width)) + 40;
      const x = B.r - w - 6, y = B.t + 6;
      g.fillStyle = "rgba(255,255,255,0.85)";
      g.fillRect(x, y, w, 18 * items.length + 6);
      g.strokeStyle = "#999";
      g.strokeRect(x, y, w, 18 * items.length + 6);
      items.forEach(([se, i], k) => {
        const col = PALETTE[(se.color === null ? i : se.color) % PALETTE.length];
        g.fillStyle = col;
        g.fillRect(x + 6, y + 11 + 18 * k, 20, 3);
        g.fillStyle = "#000";
        g.textAlign = "left";
        g.fillText(se.label, x + 32, y + 16 + 18 * k);
      });
    }

    move(e) {
      const p = this.px(e);
      if (this.drag) { this.drag[1] = p; this.draw(); return; }
      const B = this.box();
      if (p[0] < B.l || p[0] > B.r || p[1] < B.t || p[1] > B.b) { this.info.textContent = ""; return; }
      const x = this.ix(p[0]), y = this.iy(p[1]);
      let text = this.s.x_label + " = " + fmt(x) + ", " + this.s.y_label + " = " + fmt(y);
      if (this.heat) {
        const h = this.heat;
        const ix = h.xe.findIndex((v, k) => k + 1 < h.xe.length && x >= v && x < h.xe[k + 1]);
        const iy = h.ye.findIndex((v, k) => k + 1 < h.ye.length && y >= v && y < h.ye[k + 1]);
        if (ix >= 0 && iy >= 0) {
          const v = h.values[iy][ix];
          text += " — " + h.color_label + " = " + (isFinite(v) ? fmt(v) : "no data") +
            (h.flags && h.flags[iy][ix] ? " (" + h.flag_label + ")" : "");
        }
      } else {
        let best = null, bd = 400;
        this.s.series.forEach(se => se.points.forEach(q => {
          if (!isFinite(q[0]) || !isFinite(q[1])) return;
          const d = Math.hypot(this.tx(q[0]) - p[0], this.ty(q[1]) - p[1]);
          if (d < Math.sqrt(bd)) { bd = d * d; best = [se, q]; }
        }));
        if (best) text = (best[0].label || "series") + ": (" + fmt(best[1][0]) + ", " + fmt(best[1][1]) + ")";
      }
      this.info.textContent = text;
    }

    up(e) {
      if (!this.drag) return;
      const [a] = this.drag, b = this.px(e);
      this.drag = null;
      if (Math.abs(a[0] - b[0]) > 5 && Math.abs(a[1] - b[1]) > 5) {
        const xs = [this.ix(a[0]), this.ix(b[0])].sort((u, v) => u - v);
        const ys = [this.iy(a[1]), this.iy(b[1])].sort((u, v) => u - v);
        this.view = [xs[0], xs[1], ys[0], ys[1]];
      }
      this.draw();
    }
  }

  // Every <div class="dss-figure" data-figure="ID"> gets its figure from the JSON of
  // <script type="application/json" id="ID">.
  function drawAll() {
    let count = 0;
    for (const div of document.querySelectorAll("div.dss-figure")) {
      const fig = JSON.parse(document.getElementById(div.dataset.figure).textContent);
      const [rows, cols] = fig.layout;
      const grid = document.createElement("div");
      grid.className = "dss-grid";
      grid.style.gridTemplateColumns = "repeat(" + cols + ", 1fr)";
      div.appendChild(grid);
      const pw = Math.max(360, Math.floor(Math.min(1400, fig.width) / cols));
      const ph = Math.max(260, Math.floor(fig.height / rows) - 20);
      for (const spec of fig.panels) {
        const cell = document.createElement("div");
        const canvas = document.createElement("canvas");
        canvas.width = pw;
        canvas.height = ph;
        canvas.className = "dss-panel";
        const info = document.createElement("div");
        info.className = "dss-info";
        cell.appendChild(canvas);
        cell.appendChild(info);
        grid.appendChild(cell);
        new Panel(canvas, spec, info);
        count++;
      }
    }
    document.body.dataset.panels = String(count);
  }

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", drawAll);
  else drawAll();
})();
