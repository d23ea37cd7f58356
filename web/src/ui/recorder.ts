/**
 * Recording a video model with the webcam and microphone (the thesis's first
 * step, §4.2 / §5.1): live preview with a face guide, a 3-2-1 countdown,
 * MediaRecorder (WebM), review, retake, use.
 */

const $ = <T extends HTMLElement = HTMLElement>(id: string): T => document.getElementById(id) as T;

function pickMime(): string {
  for (const m of ['video/webm;codecs=vp9,opus', 'video/webm;codecs=vp8,opus', 'video/webm']) {
    if (MediaRecorder.isTypeSupported(m)) return m;
  }
  return '';
}

let wired = false;
let stream: MediaStream | null = null;
let recorder: MediaRecorder | null = null;
let recorded: Blob | null = null;
let reviewUrl = '';
let onUse: (blob: Blob, name: string) => void = () => undefined;
let onError: (msg: string) => void = () => undefined;
let timers: number[] = [];

function show(phase: 'live' | 'countdown' | 'recording' | 'review'): void {
  $('rec-start').hidden = phase !== 'live';
  $('rec-stop').hidden = phase !== 'recording';
  $('rec-retake').hidden = phase !== 'review';
  $('rec-use').hidden = phase !== 'review';
  $('rec-live').hidden = phase === 'review';
  $('rec-review').hidden = phase !== 'review';
  $('rec-guide').toggleAttribute('hidden', phase === 'review');
  $('rec-countdown').hidden = phase !== 'countdown';
  $('rec-timer').hidden = phase !== 'recording';
  $<HTMLSelectElement>('rec-seconds').disabled = phase !== 'live';
  $('record-dialog').dataset.phase = phase;
}

function clearTimers(): void {
  timers.forEach((t) => clearTimeout(t));
  timers = [];
}

function stopStream(): void {
  stream?.getTracks().forEach((t) => t.stop());
  stream = null;
}

async function startLive(): Promise<boolean> {
  try {
    stream = await navigator.mediaDevices.getUserMedia({
      video: { width: { ideal: 640 }, height: { ideal: 480 }, frameRate: { ideal: 30 }, facingMode: 'user' },
      audio: true,
    });
  } catch (e) {
    try {
      stream = await navigator.mediaDevices.getUserMedia({ video: true, audio: false });
      onError('No microphone could be opened: the recording will have no sound.');
    } catch {
      onError(
        `The camera could not be opened (${e instanceof Error ? e.message : String(e)}). Allow camera access, or choose a video file instead.`,
      );
      return false;
    }
  }
  const live = $<HTMLVideoElement>('rec-live');
  live.srcObject = stream;
  await live.play().catch(() => undefined);
  show('live');
  return true;
}

function countdown(): void {
  const el = $('rec-countdown');
  show('countdown');
  let n = 3;
  el.textContent = String(n);
  const tick = () => {
    n--;
    if (n <= 0) {
      record();
      return;
    }
    el.textContent = String(n);
    timers.push(window.setTimeout(tick, 1000));
  };
  timers.push(window.setTimeout(tick, 1000));
}

function record(): void {
  if (!stream) return;
  const mime = pickMime();
  const chunks: Blob[] = [];
  try {
    recorder = new MediaRecorder(stream, mime ? { mimeType: mime, videoBitsPerSecond: 2_500_000 } : undefined);
  } catch (e) {
    onError(`Recording is not supported here: ${e instanceof Error ? e.message : String(e)}`);
    show('live');
    return;
  }
  recorder.ondataavailable = (e) => e.data.size && chunks.push(e.data);
  recorder.onstop = () => {
    recorded = new Blob(chunks, { type: recorder?.mimeType || 'video/webm' });
    if (reviewUrl) URL.revokeObjectURL(reviewUrl);
    reviewUrl = URL.createObjectURL(recorded);
    const review = $<HTMLVideoElement>('rec-review');
    review.src = reviewUrl;
    show('review');
  };
  const secs = Number($<HTMLSelectElement>('rec-seconds').value) || 5;
  const t0 = performance.now();
  const timer = $('rec-timer');
  const tick = () => {
    if (recorder?.state !== 'recording') return;
    const left = Math.max(0, secs - (performance.now() - t0) / 1000);
    timer.textContent = `● REC ${left.toFixed(1)} s`;
    timers.push(window.setTimeout(tick, 100));
  };
  recorder.start(250);
  show('recording');
  tick();
  timers.push(window.setTimeout(() => stop(), secs * 1000));
}

function stop(): void {
  clearTimers();
  if (recorder && recorder.state !== 'inactive') recorder.stop();
}

function close(): void {
  clearTimers();
  if (recorder && recorder.state !== 'inactive') {
    recorder.onstop = null;
    recorder.stop();
  }
  recorder = null;
  stopStream();
  $<HTMLVideoElement>('rec-review').removeAttribute('src');
  const dlg = $<HTMLDialogElement>('record-dialog');
  if (dlg.open) dlg.close();
}

export function openRecorder(use: (blob: Blob, name: string) => void, error: (msg: string) => void): void {
  onUse = use;
  onError = error;
  const dlg = $<HTMLDialogElement>('record-dialog');
  if (!wired) {
    wired = true;
    $('rec-start').addEventListener('click', countdown);
    $('rec-stop').addEventListener('click', stop);
    $('rec-retake').addEventListener('click', () => {
      recorded = null;
      $<HTMLVideoElement>('rec-review').pause();
      show('live');
    });
    $('rec-use').addEventListener('click', () => {
      const blob = recorded;
      close();
      if (blob) onUse(blob, `recording-${new Date().toISOString().slice(0, 19).replace(/[:T]/g, '-')}.webm`);
    });
    $('rec-close').addEventListener('click', close);
    dlg.addEventListener('cancel', close);
  }
  if (!navigator.mediaDevices?.getUserMedia || typeof MediaRecorder === 'undefined') {
    error('This browser cannot record from a camera here (it needs a secure page, https or localhost).');
    return;
  }
  dlg.showModal();
  show('live');
  void startLive().then((ok) => {
    if (!ok) close();
  });
}
