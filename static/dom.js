// mecanum-sim explorer: the page's elements, and the form's number boxes.
export const $ = (id) => document.getElementById(id);

// The form element of an API field path ("robot.m0", "torques.values[1]").
export const fieldEl = (f) => document.querySelector(`[data-field="${CSS.escape(f)}"]`);

// Numbers are typed into text boxes with a decimal keyboard, and parsed by
// the page (form_numbers.js): a number box would turn "0,25" into nothing
// or, with some keyboards, 25, without a word.
export function numericInput(input) {
  input.type = 'text'; input.inputMode = 'decimal'; input.autocomplete = 'off'; input.spellcheck = false;
  input.classList.add('num');
}

// Ids for the error lines, unique over the page (field_errors.js adds some).
let errorIds = 0;
export const nextErrorId = () => `err-${++errorIds}`;

// The error line of a field, announced and linked to it (aria-describedby).
function errorFor(input) {
  const err = document.createElement('span');
  err.className = 'field-error'; err.setAttribute('aria-live', 'polite');
  err.id = nextErrorId();
  input.setAttribute('aria-describedby', err.id);
  return err;
}

export function numberInput(field, value, label, unit, id) {
  const wrap = document.createElement('label');
  wrap.innerHTML = `<span>${label}${unit ? ` (${unit})` : ''}</span> `;
  const input = document.createElement('input');
  numericInput(input); input.value = value;
  input.dataset.field = field;
  if (id) input.id = id;
  wrap.appendChild(input);
  wrap.appendChild(errorFor(input));
  return wrap;
}
