// Strip charts on a canvas: the project's own drawing, shared by the run and rig consoles.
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
