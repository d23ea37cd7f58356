import init, { pointModel } from './wasm-pkg/talkface.js';

const status = document.getElementById('status')!;
init().then(() => {
  const model = JSON.parse(pointModel()) as { names: string[] };
  status.textContent = `engine ready: ${model.names.length}-point mouth model`;
}).catch((e: unknown) => {
  status.textContent = `engine failed to load: ${String(e)}`;
});
