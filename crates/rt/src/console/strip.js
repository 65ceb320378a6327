// The script shared by the run and rig consoles (served from the binary, inlined into each page):
// strip charts on a canvas (the project's own drawing), the traces' buffers, the hysteresis loop,
// the lateness histogram and the STOP button. Each page defines KEEP and D (its traces) first.
function range(arrs) { let lo = Infinity, hi = -Infinity; for (const a of arrs) for (const v of a) if (isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } if (!isFinite(lo)) return [-1, 1]; if (hi - lo < 1e-12) { lo -= 0.5; hi += 0.5; } const h = 0.05 * (hi - lo); return [lo - h, hi + h]; }
function fmt(v) { return Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-2 && v !== 0) ? v.toExponential(1) : String(Number(v.toPrecision(3))); }
function frame(c, xr, yr) {
  const g = c.getContext("2d"), W = c.width, H = c.height, B = {l: 60, r: W - 10, t: 22, b: H - 28};
  g.fillStyle = "#fff"; g.fillRect(0, 0, W, H);
  g.fillStyle = "#000"; g.font = "13px sans-serif"; g.textAlign = "center"; g.fillText(c.dataset.title, W / 2, 15);
  g.strokeStyle = "#888"; g.strokeRect(B.l, B.t, B.r - B.l, B.b - B.t);
  g.font = "11px sans-serif";
  for (let i = 0; i <= 4; i++) {
    const yv = yr[0] + i * (yr[1] - yr[0]) / 4, Y = B.b - i * (B.b - B.t) / 4;
    g.textAlign = "right"; g.fillText(fmt(yv), B.l - 4, Y + 4);
    const xv = xr[0] + i * (xr[1] - xr[0]) / 4, X = B.l + i * (B.r - B.l) / 4;
    g.textAlign = "center"; g.fillText(fmt(xv), X, B.b + 14);
  }
  const tx = v => B.l + (v - xr[0]) / (xr[1] - xr[0]) * (B.r - B.l);
  const ty = v => B.b - (v - yr[0]) / (yr[1] - yr[0]) * (B.b - B.t);
  return {g, tx, ty, B};
}
function line(f, xs, ys, col) {
  const g = f.g; g.save(); g.beginPath(); g.rect(f.B.l, f.B.t, f.B.r - f.B.l, f.B.b - f.B.t); g.clip();
  g.strokeStyle = col; g.lineWidth = 1.5; g.beginPath(); let pen = false;
  for (let i = 0; i < Math.min(xs.length, ys.length); i++) { if (!isFinite(xs[i]) || !isFinite(ys[i])) { pen = false; continue; } const X = f.tx(xs[i]), Y = f.ty(ys[i]); if (pen) g.lineTo(X, Y); else { g.moveTo(X, Y); pen = true; } }
  g.stroke(); g.restore();
}
function push(k, v, scale) { for (const x of v) D[k].push(x === null ? NaN : x * scale); if (D[k].length > KEEP) D[k].splice(0, D[k].length - KEEP); }
function strip(id, series) {
  const c = document.getElementById(id);
  const f = frame(c, range([D.t]), range(series.map(s => D[s[0]])));
  for (const [k, col] of series) line(f, D.t, D[k], col);
  c.dataset.points = String(D.t.length);
}
function hysteresis(id) {
  const c = document.getElementById(id);
  const f = frame(c, range([D.x_p]), range([D.f_p]));
  line(f, D.x_p, D.f_p, "#ff7f0e"); c.dataset.points = String(D.x_p.length);
}
function histogram(id, hist) {
  const h = document.getElementById(id);
  const mx = Math.max(1, ...hist);
  const fh = frame(h, [0, 1050], [0, Math.log10(mx) + 0.2]);
  fh.g.fillStyle = "#1f77b4";
  hist.forEach((v, i) => { if (v > 0) { const X0 = fh.tx(i * 50), X1 = fh.tx(i * 50 + 45), Y = fh.ty(Math.log10(v) + 0.1); fh.g.fillRect(X0, Y, X1 - X0, fh.B.b - Y); } });
  h.dataset.points = String(hist.reduce((a, b) => a + b, 0));
}
function stopButton(readOnly) {
  const tok = document.getElementById("token"), btn = document.getElementById("stop");
  tok.addEventListener("input", () => { btn.disabled = tok.value.length === 0; document.getElementById("stopmsg").textContent = btn.disabled ? readOnly : "STOP armed"; });
  btn.addEventListener("click", async () => {
    const r = await fetch("/stop", {method: "POST", headers: {"X-DSS-Token": tok.value}});
    const text = await r.text();
    document.getElementById("stopmsg").textContent = (r.ok ? "" : "refused (" + r.status + "): ") + text.trim();
    document.body.dataset.stopStatus = String(r.status);
  });
}
