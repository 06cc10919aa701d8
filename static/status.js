// mecanum-sim explorer: the comparison view's status line (#status).
import { $ } from './dom.js';

export function setStatus(text, kind) {
  $('status').textContent = text;
  $('status').className = kind || '';
}
