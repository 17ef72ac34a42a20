// frame_loader.js: a frame's field files, fetched and parsed in a worker (frame-worker.js).
import { API, authHeaders } from './api.js';

export class FrameLoader {
  constructor() {
    this.worker = new Worker(new URL('./frame-worker.js', import.meta.url));
    this.seq = 0;
    this.waiting = new Map();
    this.worker.onmessage = (e) => {
      const w = this.waiting.get(e.data.req);
      if (!w) return;
      this.waiting.delete(e.data.req);
      e.data.ok ? w.resolve(e.data) : w.reject(Object.assign(new Error(e.data.error), { status: e.data.status }));
    };
  }
  load(jobId, kind, frame) {
    const req = ++this.seq;
    const url = new URL(`${API}/jobs/${jobId}/fields/${kind}?frame=${frame}`, location.href).href;
    return new Promise((resolve, reject) => {
      this.waiting.set(req, { resolve, reject });
      this.worker.postMessage({ req, url, kind, headers: authHeaders() });
    });
  }
}
