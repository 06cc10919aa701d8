// mecanum-sim explorer: the server's and the page's messages at the fields
// they are about.
import { $, fieldEl, nextErrorId } from './dom.js';

export function clearFieldErrors() {
  document.querySelectorAll('.field-error').forEach((e) => { e.textContent = ''; });
  document.querySelectorAll('[aria-invalid]').forEach((e) => e.removeAttribute('aria-invalid'));
}

// The element for an API field path, walking up "torques.values[1][3]" ->
// "torques.values[1]" -> "torques.values" -> "torques" until one exists.
function findFieldTarget(field) {
  for (let f = field; ;) {
    const el = fieldEl(f);
    if (el) return el;
    const up = f.replace(/(\[\d+\]|\.[^.[\]]+)$/, '');
    if (up === f) break;
    f = up;
  }
  if (field.startsWith('torques')) return $('torque-editor');
  if (field.startsWith('drive')) return $('drive-kind');
  if (field.startsWith('model')) return $('models');
  return null;
}

// Puts the server's message next to the field it names; returns the element
// marked, or null when the page has no such field.
export function showFieldError(field, message, element) {
  const target = element || findFieldTarget(field);
  if (!target) return null;
  const details = target.closest('details');
  if (details) details.open = true;
  target.setAttribute('aria-invalid', 'true');
  let err = target.querySelector('.field-error');
  if (target.tagName === 'INPUT' || target.tagName === 'SELECT') {
    err = target.parentElement.querySelector('.field-error');
    const label = target.closest('label');
    if (!err && label && label.nextElementSibling && label.nextElementSibling.classList.contains('field-error'))
      err = label.nextElementSibling;
    if (!err) err = target.closest('.profile-editor, fieldset').querySelector('.field-error');
    if (err) {
      if (!err.id) err.id = nextErrorId();
      target.setAttribute('aria-describedby', err.id);
    }
  }
  if (err) err.textContent = message;
  if (target.focus) target.focus();
  return target;
}
