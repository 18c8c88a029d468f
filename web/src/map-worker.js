// A speed map's worker: it loads its own copy of the core, builds the map from the model, the
// base values and the two axes' specs (exactly as the main thread checked it), then computes
// the chunks of point indices the main thread hands it, one message per chunk, posting each
// chunk's points back as the core's JSON text (parsed on the main thread).
import init, { speed_map } from './vibrobot_web.js';

let map = null;

self.onmessage = async (e) => {
  const msg = e.data;
  try {
    if (msg.type === 'init') {
      await init();
      map = speed_map(msg.model, msg.values, msg.slow, msg.fast);
      self.postMessage({ type: 'ready' });
    } else if (msg.type === 'work') {
      const json = map.points(msg.start, msg.end);
      self.postMessage({ type: 'points', start: msg.start, end: msg.end, json });
    }
  } catch (err) {
    self.postMessage({ type: 'error', message: err instanceof Error ? err.message : String(err) });
  }
};
