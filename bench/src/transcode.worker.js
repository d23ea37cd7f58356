// The ceiling of any export: a bare mediabunny transcode of the video model, decode → draw →
// encode, with the audio re-encoded to Opus, in a worker as the page's export runs. Same codec
// choice, bitrate rule and audio settings as web/src/job.worker.ts, so that the only difference
// is talkface's work per frame (read-back, tracking points lookup, compositing, put-back).
import {
  AudioSampleSink, AudioSampleSource, BlobSource, BufferTarget, canEncodeVideo, Input, MP4, Output,
  VideoSample, VideoSampleSink, VideoSampleSource, WEBM, WebMOutputFormat,
} from 'mediabunny';

/** The page's bitrate rule (job.worker.ts videoBitrate): 0.2 bit per pixel per frame. */
function videoBitrate(w, h, fps) {
  return Math.round(Math.max(1_000_000, Math.min(25_000_000, w * h * Math.min(60, fps || 30) * 0.2)));
}

async function transcode({ url, width, height }) {
  const blob = await (await fetch(url)).blob();
  const input = new Input({ formats: [MP4, WEBM], source: new BlobSource(blob) });
  const video = await input.getPrimaryVideoTrack();
  const audio = await input.getPrimaryAudioTrack();
  const w = width || (await video.getDisplayWidth());
  const h = height || (await video.getDisplayHeight());
  const stats = await video.computePacketStats(200);
  const fps = stats.averagePacketRate || 30;
  const codec = (await canEncodeVideo('vp9', { width: w, height: h })) ? 'vp9' : 'vp8';
  const canvas = new OffscreenCanvas(w, h);
  const ctx = canvas.getContext('2d');
  const target = new BufferTarget();
  const output = new Output({ format: new WebMOutputFormat(), target });
  const videoSource = new VideoSampleSource({ codec, bitrate: videoBitrate(w, h, fps), sizeChangeBehavior: 'deny' });
  output.addVideoTrack(videoSource);
  let audioSource = null;
  if (audio) {
    audioSource = new AudioSampleSource({
      codec: 'opus', bitrate: 96_000,
      transform: { sampleRate: 48_000, numberOfChannels: Math.min(2, Math.max(1, audio.numberOfChannels)) },
    });
    output.addAudioTrack(audioSource);
  }
  await output.start();
  const t0 = performance.now();
  let frames = 0;
  const videoLoop = async () => {
    const sink = new VideoSampleSink(video);
    for await (const sample of sink.samples()) {
      const ts = sample.timestamp;
      const dur = sample.duration || 1 / fps;
      try {
        sample.drawWithFit(ctx, { fit: 'fill' });
      } finally {
        sample.close();
      }
      const out = new VideoSample(canvas, { timestamp: Math.max(0, ts), duration: dur });
      try {
        await videoSource.add(out);
      } finally {
        out.close();
      }
      frames++;
    }
    videoSource.close();
  };
  const audioLoop = async () => {
    if (!audioSource) return;
    const sink = new AudioSampleSink(audio);
    for await (const raw of sink.samples()) {
      let s = raw;
      try {
        const t = s.timestamp;
        if (t + s.duration <= 0) continue;
        if (t < 0) s = s.trim(Math.round(-t * s.sampleRate));
        s.setTimestamp(Math.max(0, t));
        await audioSource.add(s);
      } finally {
        if (s !== raw) s.close();
        raw.close();
      }
    }
    audioSource.close();
  };
  await Promise.all([videoLoop(), audioLoop()]);
  await output.finalize();
  const seconds = (performance.now() - t0) / 1000;
  input.dispose();
  return { frames, seconds, fps: frames / seconds, codec, bytes: target.buffer ? target.buffer.byteLength : 0, audio: !!audio };
}

self.onmessage = async (e) => {
  const { id, args } = e.data;
  try {
    self.postMessage({ id, result: await transcode(args) });
  } catch (err) {
    self.postMessage({ id, error: String((err && err.message) || err) });
  }
};
