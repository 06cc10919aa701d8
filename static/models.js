// mecanum-sim explorer: the three models, how each is drawn, and the
// robot's and the initial state's numbers as the form and the API name them.
export const MODELS = ['exact', 'approximate', 'approximate_nonholonomic'];
// Okabe & Ito's colour-blind-safe hues (blue, vermillion, bluish green),
// darkened for text contrast on white, and a line style per model, so that
// no pair differs only by red and green or only by colour.
export const COLOR = { exact: '#0072b2', approximate: '#c84e00', approximate_nonholonomic: '#007a5e' };
export const LABEL = { exact: 'exact', approximate: 'approximate', approximate_nonholonomic: 'approx. non-holonomic' };
export const MODEL_DASH = { exact: 'solid', approximate: 'dash', approximate_nonholonomic: 'dot' };
export const WHEEL_DASH = ['solid', 'dash', 'dot', 'dashdot'];
export const ROBOT = [
  ['m0', 'kg', 3.1, 'body mass'], ['m1', 'kg', 0.35, 'wheel mass'], ['R', 'm', 0.05, 'wheel radius'],
  ['rho', 'm', 0.15, 'C to axle'], ['l', 'm', 0.15, 'half track'], ['J0', 'kg m²', 0.032, 'body inertia'],
  ['J1', 'kg m²', 6.25e-4, 'wheel, axle'], ['J2', 'kg m²', 3.13e-4, 'wheel, vertical'],
];
export const INITIAL = [['x', 'm'], ['y', 'm'], ['psi', 'rad'], ['v_xi', 'm/s'], ['v_eta', 'm/s'], ['omega', 'rad/s']];
