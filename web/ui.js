// ui.js: the page's small shared pieces: the element query, the toasts, the token prompt and
// downloads that carry the bearer token.
import { ApiError, authHeaders, el, setToken, token } from './api.js';

export const $ = (sel) => document.querySelector(sel);

export function toast(msg, kind = 'error') {
  const t = el('div', { class: `toast ${kind}`, role: kind === 'error' ? 'alert' : 'status', text: msg });
  $('#toasts').append(t);
  setTimeout(() => t.remove(), 6000);
}

export function askToken() {
  const t = prompt('This demd needs a bearer token (see its --token-file):');
  if (t) { setToken(t.trim()); location.reload(); }
}

// A plain link sends no Authorization header: with a token (demd --token-file) a download is
// fetched with it and saved from memory instead.
export async function downloadWithToken(ev, href, name) {
  if (!token() || ev.currentTarget.classList.contains('disabled')) return;
  ev.preventDefault();
  try {
    const res = await fetch(href, { headers: authHeaders() });
    if (!res.ok) throw new ApiError(res.status, null, `download failed: HTTP ${res.status}`);
    saveBlob(await res.blob(), name);
  } catch (e) {
    toast(`Download: ${e.message}`);
  }
}

// Saves a Blob made in the page as a download named `name`.
export function saveBlob(blob, name) {
  const url = URL.createObjectURL(blob);
  const tmp = document.createElement('a');
  tmp.href = url;
  tmp.download = name;
  document.body.appendChild(tmp);
  tmp.click();
  tmp.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}
