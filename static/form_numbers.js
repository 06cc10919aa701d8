// mecanum-sim explorer: the form's numbers, parsed by the page, with the
// reason kept for each box that has a problem.

// Boxes with a problem -> why, since the last run's check (the comparison
// view clears it and shows them at their fields).
export const inputProblems = new Map();
const NUMBER = /^[+-]?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$/i;

// A form number, or NaN with the reason kept for the field (inputProblems).
export function num(el) {
  const text = el.value.trim();
  let why = null;
  if (text === '') why = 'required: type a number';
  else if (/^[+-]?\d*,\d+$/.test(text)) why = `use a decimal point: ${text.replace(',', '.')}, not ${text}`;
  else if (!NUMBER.test(text)) why = `"${text}" is not a number`;
  if (why) { inputProblems.set(el, why); return NaN; }
  return Number(text);
}
