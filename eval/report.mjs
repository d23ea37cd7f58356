// The eval's outputs (scripts/eval.mjs): the text table for stdout and the self-contained HTML
// page (inline SVG, no scripts) with the two opening curves per clip × photo × mode.

const fmt = (v, d = 2) => (v === null || v === undefined || !Number.isFinite(v) ? '–' : v.toFixed(d));
const pad = (s, n) => String(s).padEnd(n);
const lpad = (s, n) => String(s).padStart(n);

/** The table printed to stdout. */
export function textReport(r) {
  const L = [];
  L.push('');
  L.push('Tracking error against the reference landmarks (px; overall = the 9 named points pooled over all frames)');
  L.push(`${pad('clip', 8)}${pad('mode', 12)}${lpad('mean', 7)}${lpad('p95', 7)}${lpad('worst', 8)}  worst frame (its mean)   per point mean/p95`);
  for (const t of r.tracking) {
    if (t.status !== 'ok') {
      L.push(`${pad(t.clip, 8)}${pad(t.mode, 12)}  ${t.status}${t.error ? `: ${t.error}` : ''}`);
      continue;
    }
    const pts = Object.entries(t.points).map(([n, s]) => `${n} ${fmt(s.mean, 1)}/${fmt(s.p95, 1)}`).join('  ');
    L.push(`${pad(t.clip, 8)}${pad(t.mode, 12)}${lpad(fmt(t.mean), 7)}${lpad(fmt(t.p95), 7)}${lpad(fmt(t.worst), 8)}  `
      + `${pad(`#${t.worstFrame} (${fmt(t.worstFrameMean)})`, 23)}  ${pts}`);
  }
  const heads = r.tracking.filter((t) => t.status === 'ok' && t.head && t.head.frames);
  if (heads.length) {
    L.push('');
    L.push('Head motion the engine took out (its similarity, reference frame → frame; identity = not compensated)');
    for (const t of heads) {
      const h = t.head;
      L.push(`${pad(t.clip, 8)}${pad(t.mode, 12)}  scale ${fmt(h.scaleMin, 3)}–${fmt(h.scaleMax, 3)}, rotation ${fmt(h.degMin, 1)}–${fmt(h.degMax, 1)}°, shift ≤ ${fmt(h.shiftMax, 1)} px`);
    }
  }
  L.push('');
  L.push('Mouth transfer: opening = inner-lip gap / mouth width at the reference frame, detector on the model and on the output;');
  L.push('PSNR of the output against the photo outside its mouth-and-chin box');
  L.push(`${pad('clip', 8)}${pad('photo', 16)}${pad('mode', 12)}${lpad('r', 7)}${lpad('r head', 8)}${lpad('r outer', 8)}${lpad('MAD MW', 9)}${lpad('MAD px', 8)}${lpad('MADΔ MW', 9)}${lpad('PSNR', 7)}${lpad('min', 7)}${lpad('measured', 10)}${lpad('no face', 9)}`);
  for (const t of r.transfer) {
    if (t.status !== 'ok') {
      L.push(`${pad(t.clip, 8)}${pad(t.photo, 16)}${pad(t.mode, 12)}  ${t.status}${t.error ? `: ${t.error}` : ''}`);
      continue;
    }
    L.push(`${pad(t.clip, 8)}${pad(t.photo, 16)}${pad(t.mode, 12)}${lpad(fmt(t.pearson, 3), 7)}${lpad(fmt(t.pearsonHead, 3), 8)}${lpad(fmt(t.pearsonOuter, 3), 8)}${lpad(fmt(t.madRatio, 4), 9)}${lpad(fmt(t.madPx), 8)}${lpad(fmt(t.madDelta, 4), 9)}`
      + `${lpad(fmt(t.psnrMean, 1), 7)}${lpad(fmt(t.psnrMin, 1), 7)}${lpad(`${t.measuredFrames ?? t.frames}/${t.frames}`, 10)}${lpad(t.missed, 9)}`);
  }
  const models = r.clips.filter((c) => c.model?.vsReference);
  if (models.length) {
    L.push('');
    L.push(`Video models' own curves, detector against the reference landmarks: ${models.map((c) => `${c.name} r = ${fmt(c.model.vsReference.pearson, 3)}, MAD ${fmt(c.model.vsReference.madRatio, 4)} MW`).join('; ')}`);
  }
  if (r.modes.notAvailable.length) L.push(`Not available in this build of the page: ${r.modes.notAvailable.join(', ')} (it offers ${r.modes.offered.join(', ')})`);
  L.push(`${r.seconds} s on ${r.machine.cpus} × ${r.machine.cpu}`);
  L.push('');
  return L.join('\n');
}

const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);

/** An SVG line chart of curves (`{ values, color, label }`) over frame index. */
function chart(curves, { width = 640, height = 170 } = {}) {
  const m = { l: 44, r: 10, t: 10, b: 22 };
  const n = Math.max(2, ...curves.map((c) => c.values.length));
  const all = curves.flatMap((c) => c.values.filter(Number.isFinite));
  let lo = Math.min(0, ...all);
  let hi = Math.max(0.05, ...all);
  if (!(hi > lo)) hi = lo + 1;
  const x = (i) => m.l + ((width - m.l - m.r) * i) / (n - 1);
  const y = (v) => m.t + (height - m.t - m.b) * (1 - (v - lo) / (hi - lo));
  const parts = [];
  parts.push(`<svg xmlns="http://www.w3.org/2000/svg" width="${width}" height="${height}" viewBox="0 0 ${width} ${height}" role="img">`);
  parts.push(`<rect x="${m.l}" y="${m.t}" width="${width - m.l - m.r}" height="${height - m.t - m.b}" fill="#fafafa" stroke="#ccc"/>`);
  const ticks = 4;
  for (let k = 0; k <= ticks; k++) {
    const v = lo + ((hi - lo) * k) / ticks;
    parts.push(`<line x1="${m.l}" x2="${width - m.r}" y1="${y(v).toFixed(1)}" y2="${y(v).toFixed(1)}" stroke="#eee"/>`);
    parts.push(`<text x="${m.l - 4}" y="${(y(v) + 3).toFixed(1)}" font-size="10" text-anchor="end" fill="#555">${v.toFixed(2)}</text>`);
  }
  for (let k = 0; k <= 5; k++) {
    const i = Math.round(((n - 1) * k) / 5);
    parts.push(`<text x="${x(i).toFixed(1)}" y="${height - 6}" font-size="10" text-anchor="middle" fill="#555">${i}</text>`);
  }
  for (const c of curves) {
    // Frames not measured (--step) are bridged; gaps longer than 4 frames lift the pen.
    let d = '';
    let last = -Infinity;
    c.values.forEach((v, i) => {
      if (!Number.isFinite(v)) return;
      d += `${i - last <= 4 ? 'L' : 'M'}${x(i).toFixed(1)} ${y(v).toFixed(1)}`;
      last = i;
    });
    parts.push(`<path d="${d}" fill="none" stroke="${c.color}" stroke-width="${c.width ?? 1.5}"${c.dash ? ` stroke-dasharray="${c.dash}"` : ''}><title>${esc(c.label)}</title></path>`);
  }
  parts.push('</svg>');
  return parts.join('');
}

const COLORS = { model: '#1f6fb4', ref: '#9ab', output: '#e8711a' };

/** The HTML page. */
export function htmlReport(r) {
  const h = [];
  h.push('<!doctype html><html lang="en"><head><meta charset="utf-8"><title>talkface fidelity report</title>');
  h.push('<style>body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222;max-width:1400px}table{border-collapse:collapse;margin:.5em 0 1.5em}'
    + 'td,th{border:1px solid #ddd;padding:2px 6px;text-align:right}th{background:#f4f4f4}td.l,th.l{text-align:left}'
    + '.bad{color:#b00;font-weight:600}.na{color:#888}figure{display:inline-block;margin:0 1em 1em 0;vertical-align:top}figcaption{font-size:12px}'
    + '.key span{display:inline-block;width:1.6em;height:3px;vertical-align:middle;margin:0 .3em 0 1em}</style></head><body>');
  h.push('<h1>talkface fidelity report</h1>');
  h.push(`<p>${esc(r.date)} · ${r.seconds} s on ${r.machine.cpus} × ${esc(r.machine.cpu)} · node ${esc(r.machine.node)}${r.frameLimit ? ` · first ${r.frameLimit} frames only` : ''}`
    + `${r.modes.notAvailable.length ? ` · <span class="na">not available in this build: ${esc(r.modes.notAvailable.join(', '))}</span>` : ''}</p>`);
  h.push('<h2>Definitions</h2><ul>');
  for (const [k, v] of Object.entries(r.definitions)) h.push(`<li><b>${esc(k)}</b>: ${esc(v)}</li>`);
  h.push('</ul>');

  h.push('<h2>(a) Tracking error against the reference landmarks (px)</h2>');
  const names = [...new Set(r.tracking.flatMap((t) => (t.points ? Object.keys(t.points) : [])))];
  h.push('<table><tr><th class="l">clip</th><th class="l">mode</th><th>mean</th><th>p95</th><th>worst</th><th>worst frame</th>');
  for (const n of names) h.push(`<th>${esc(n)}<br>mean / p95 / worst @frame</th>`);
  h.push('</tr>');
  for (const t of r.tracking) {
    h.push(`<tr><td class="l">${esc(t.clip)}</td><td class="l">${esc(t.mode)}</td>`);
    if (t.status !== 'ok') {
      h.push(`<td class="l na" colspan="${4 + names.length}">${esc(t.status)}${t.error ? `: ${esc(t.error)}` : ''}</td></tr>`);
      continue;
    }
    h.push(`<td class="${t.mean > 2 ? 'bad' : ''}">${fmt(t.mean)}</td><td class="${t.p95 > 5 ? 'bad' : ''}">${fmt(t.p95)}</td><td>${fmt(t.worst)}</td><td>#${t.worstFrame} (${fmt(t.worstFrameMean)})</td>`);
    for (const n of names) {
      const s = t.points[n];
      h.push(s ? `<td>${fmt(s.mean)} / ${fmt(s.p95)} / ${fmt(s.worst)} @${s.worstFrame}</td>` : '<td>–</td>');
    }
    h.push('</tr>');
  }
  h.push('</table>');
  h.push('<p>Targets of issue 4: mean ≤ 2 px, p95 ≤ 5 px (red when missed).</p>');
  const heads = r.tracking.filter((t) => t.status === 'ok' && t.head && t.head.frames);
  if (heads.length) {
    h.push('<p>Head motion the engine took out (its similarity, reference frame → frame; identity = not compensated):</p><ul>');
    for (const t of heads) {
      const x = t.head;
      h.push(`<li>${esc(t.clip)} · ${esc(t.mode)}: scale ${fmt(x.scaleMin, 3)}–${fmt(x.scaleMax, 3)}, rotation ${fmt(x.degMin, 1)}–${fmt(x.degMax, 1)}°, shift ≤ ${fmt(x.shiftMax, 1)} px</li>`);
    }
    h.push('</ul>');
  }

  h.push('<h2>(b) Mouth transfer and (c) PSNR outside the mouth box</h2>');
  h.push('<table><tr><th class="l">clip</th><th class="l">photo</th><th class="l">mode</th><th>Pearson r</th><th>r, head scale out</th><th>r, outer lips</th><th>MAD (mouth widths)</th><th>MAD (px)</th><th>MAD of the change since frame 0 (mouth widths / px)</th>'
    + '<th>PSNR mean (dB)</th><th>PSNR min (dB) @frame</th><th>frames measured / all</th><th>no face</th></tr>');
  for (const t of r.transfer) {
    h.push(`<tr><td class="l">${esc(t.clip)}</td><td class="l">${esc(t.photo)}</td><td class="l">${esc(t.mode)}</td>`);
    if (t.status !== 'ok') {
      h.push(`<td class="l na" colspan="10">${esc(t.status)}${t.error ? `: ${esc(t.error)}` : ''}</td></tr>`);
      continue;
    }
    h.push(`<td class="${t.pearson < 0.9 ? 'bad' : ''}">${fmt(t.pearson, 3)}</td><td class="${t.pearsonHead < 0.9 ? 'bad' : ''}">${fmt(t.pearsonHead, 3)}</td><td>${fmt(t.pearsonOuter, 3)}</td><td>${fmt(t.madRatio, 4)}</td><td>${fmt(t.madPx)}</td><td>${fmt(t.madDelta, 4)} / ${fmt(t.madDeltaPx)}</td>`
      + `<td>${fmt(t.psnrMean, 1)}</td><td>${fmt(t.psnrMin, 1)} @${t.psnrMinFrame}</td><td>${t.measuredFrames ?? t.frames} / ${t.frames}</td><td>${t.missed}</td></tr>`);
  }
  h.push('</table><p>Target of issue 4: r ≥ 0.9 (red when missed).</p>');

  h.push('<h2>Opening curves</h2>');
  h.push(`<p class="key">opening / mouth width over frames:<span style="background:${COLORS.model}"></span>video model (detector)`
    + `<span style="background:${COLORS.ref}"></span>video model (reference landmarks)<span style="background:${COLORS.output}"></span>rendered WebM (detector)</p>`);
  for (const c of r.clips) {
    h.push(`<h3>${esc(c.name)} <small>${c.width}×${c.height}, ${c.frames} frames${c.model?.vsReference ? `, detector vs reference r = ${fmt(c.model.vsReference.pearson, 3)}` : ''}</small></h3>`);
    for (const t of r.transfer.filter((x) => x.clip === c.name)) {
      if (t.status !== 'ok') continue;
      const curves = [];
      if (c.referenceCurve) curves.push({ values: c.referenceCurve, color: COLORS.ref, label: 'video model, reference landmarks', width: 1, dash: '3 2' });
      if (c.model) curves.push({ values: c.model.curve, color: COLORS.model, label: 'video model, detector' });
      curves.push({ values: t.curve, color: COLORS.output, label: `${t.photo} ${t.mode}, detector on the WebM` });
      h.push(`<figure>${chart(curves)}<figcaption>${esc(t.photo)} · ${esc(t.mode)} · r = ${fmt(t.pearson, 3)} · MAD ${fmt(t.madRatio, 4)} MW (${fmt(t.madPx)} px) · PSNR ${fmt(t.psnrMean, 1)} dB</figcaption></figure>`);
    }
  }
  h.push('</body></html>\n');
  return h.join('\n');
}
