// mecanum-sim explorer: Plotly, loaded without holding up the page.
//
// Plotly is the page's largest file (0.5 MB gzip'd, 2.5 s on a 1.6 Mbit/s
// link) and its longest script to run (about a second of a slow phone's
// CPU).  index.html starts its download at once (<link rel=preload>); the
// first plotlyReady() runs it as a script (app.js calls it once the preset
// buttons are painted and the first run's request has gone out, so that it
// runs while the reply downloads).  Whatever draws first awaits plotlyReady()
// (issue 25); after that, Plotly is the page's one global.
const PLOTLY_URL = document.querySelector('link[rel=preload][as=script][href*="plotly"]').href;

let ready = null; // the promise, once the script has been added

// Resolves with Plotly once its script has run; rejects, saying so, when it
// cannot be loaded (the next call tries again).
export function plotlyReady() {
  if (window.Plotly) return Promise.resolve(window.Plotly);
  if (!ready) {
    ready = new Promise((resolve, reject) => {
      const s = document.createElement('script');
      s.src = PLOTLY_URL; // the preload's URL, so the preloaded response is used
      s.addEventListener('load', () => resolve(window.Plotly));
      s.addEventListener('error', () => {
        s.remove();
        ready = null;
        reject(new Error('the plotting library (Plotly) could not be loaded from the server'));
      });
      document.head.appendChild(s);
    });
  }
  return ready;
}
