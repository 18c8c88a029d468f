// The run's measurements: every key of the report (`vibrobot simulate --json`), in the order of
// the core's list of measurements (their meanings and units), then any other report key (the
// method and the step counts). Each value cell has the id of its key with `-` for `_`
// (`mean_speed` → #mean-speed) and shows `String(value)`: the shortest text that reads back as
// the same number, so a test can compare it with the command line's JSON for equality.
import { el } from './form.js';

const idOf = (key) => key.replace(/_/g, '-');

/** The headline: a few key figures, large (the table below has them all, exactly). */
const HEADLINE = ['mean_speed', 'steady_speed', 'impacts', 'stick_fraction'];

/**
 * A measurement's meaning in the robot's own words: the core's list says "platform", "body"
 * and "restricting-spring engagements" for every robot; `words` says what they are for this
 * one (the jumper's platform is its body, its body the foot; its impacts are touch-downs).
 */
function inWords(m, words) {
  if (m.name === 'impacts') return words.impacts;
  return m.meaning.replace(/\b(platform|body)\b/g, (w) => words[w] || w);
}

export class Measurements {
  constructor(tbody, headline) {
    this.tbody = tbody;
    this.headline = headline;
  }

  /** The robot's measurement list: build the rows (empty values). */
  setModel(desc) {
    this.meta = new Map(desc.measurements.map((m) => [m.name, { ...m, meaning: inWords(m, desc.words) }]));
    this.tbody.replaceChildren();
    this.cells = new Map();
    for (const m of this.meta.values()) this.row(m.name, m.meaning, m.unit);
    this.headline.replaceChildren();
    this.big = new Map();
    for (const key of HEADLINE) {
      const m = this.meta.get(key);
      if (!m) continue;
      const value = el('span', { class: 'big-value', text: '—' });
      this.big.set(key, value);
      this.headline.append(el('div', { class: 'big' }, el('span', { class: 'big-label', text: m.meaning }), value,
        el('span', { class: 'big-unit', text: m.unit === '-' ? '' : m.unit })));
    }
  }

  row(key, meaning, unit) {
    const value = el('td', { id: idOf(key), class: 'num', text: '—' });
    const unitCell = el('td', { class: 'unit', id: `${idOf(key)}-unit`, text: unit === '-' ? '' : unit });
    this.tbody.append(el('tr', {}, el('th', { scope: 'row', text: meaning }), value, unitCell, el('td', { class: 'key', text: key })));
    this.cells.set(key, value);
  }

  /** Show `report`; `stale` marks the values as those of an earlier run. */
  show(report) {
    for (const [key, v] of Object.entries(report)) {
      if (!this.cells.has(key)) this.row(key, key.replace(/_/g, ' '), '');
      this.cells.get(key).textContent = String(v);
    }
    for (const [key, span] of this.big) {
      const v = report[key];
      // Six significant digits, as the command line's summary: large, but still a reading.
      span.textContent = typeof v === 'number' ? (Number.isInteger(v) ? String(v) : v.toPrecision(6)) : v === undefined ? '—' : String(v);
      span.title = String(v);
    }
    this.setStale(false);
  }

  setStale(stale) {
    this.tbody.classList.toggle('stale', stale);
    this.headline.classList.toggle('stale', stale);
  }
}
