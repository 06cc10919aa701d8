// mecanum-sim explorer: the page's state, shared by its views.
//
// presets: the server's; request: the form's latest run; response,
// shownRequest, shownSent ({path, body}: what the page POSTed for it),
// shownLink, shownPresetId: the run the plots show (a failed
// run leaves them); index, playing: the animation; presetId: the preset the
// form holds, if any.  The views add their own parts (map, markers, view...).
export const app = { presets: [], response: null, request: null, shownRequest: null, shownSent: null, shownLink: null, shownPresetId: null, index: 0, playing: false, presetId: null };
window.mecanumApp = app; // for the browser tests and the curious
