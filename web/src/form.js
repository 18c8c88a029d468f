// The parameter form, built from the core's table of the robot (`model(name)`): one
// <fieldset> per group, one text input per parameter (id `param-KEY`, name `KEY`), its unit,
// its meaning, and an error element `error-KEY` filled from the core's checks. The form holds
// the raw text the person typed; the core parses it (and names what is wrong).

const el = (tag, attrs = {}, ...children) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else e.setAttribute(k, v);
  }
  e.append(...children);
  return e;
};

export { el };

/**
 * Build the form for the robot description `desc` into `form`, with `values` (key → text)
 * over the defaults. Returns the list of keys in form order.
 */
export function buildForm(form, desc, values = {}) {
  form.replaceChildren();
  const keys = [];
  for (const group of desc.groups) {
    const fs = el('fieldset', { class: 'group' }, el('legend', { text: group.title }));
    for (const p of group.params) {
      keys.push(p.key);
      const input = el('input', {
        id: `param-${p.key}`,
        name: p.key,
        type: 'text',
        inputmode: 'decimal',
        autocomplete: 'off',
        spellcheck: 'false',
        title: `${p.meaning}${p.unit && p.unit !== '-' ? ` (${p.unit})` : ''}: ${p.domain}; default ${p.default}`,
        'aria-describedby': `meaning-${p.key} error-${p.key}`,
        'data-default': String(p.default),
      });
      input.value = p.key in values ? String(values[p.key]) : String(p.default);
      const label = el('label', { for: input.id, class: 'param-label' },
        el('span', { class: 'param-key', text: p.key }),
        el('span', { class: 'param-meaning', id: `meaning-${p.key}`, text: p.meaning }));
      const unit = el('span', { class: 'param-unit', text: p.unit === '-' ? '' : p.unit, title: p.unit });
      const error = el('div', { id: `error-${p.key}`, class: 'field-error', 'aria-live': 'polite' });
      fs.append(el('div', { class: 'param' }, label, input, unit, error));
    }
    form.append(fs);
  }
  return keys;
}

/** The form's values: key → raw text, every parameter. */
export function formValues(form) {
  const out = {};
  for (const input of form.querySelectorAll('input[name]')) out[input.name] = input.value;
  return out;
}

/** The values that differ from the defaults (for the command-line line). */
export function changedValues(form) {
  const out = {};
  for (const input of form.querySelectorAll('input[name]')) {
    if (input.value.trim() !== input.dataset.default) out[input.name] = input.value.trim();
  }
  return out;
}

/**
 * Show `errors` (`[{field, message}]` from the core) next to their fields; returns the errors
 * that name no field of the form (shown elsewhere by the caller).
 */
export function showErrors(form, errors) {
  const byField = new Map();
  for (const e of errors) {
    if (!byField.has(e.field)) byField.set(e.field, []);
    byField.get(e.field).push(e.message);
  }
  const orphans = [];
  for (const e of errors) if (!form.querySelector(`#error-${CSS.escape(e.field)}`)) orphans.push(e);
  for (const input of form.querySelectorAll('input[name]')) {
    const messages = byField.get(input.name);
    const box = form.querySelector(`#error-${CSS.escape(input.name)}`);
    if (messages) {
      box.textContent = messages.join(' ');
      input.setAttribute('aria-invalid', 'true');
    } else {
      box.textContent = '';
      input.removeAttribute('aria-invalid');
    }
  }
  return orphans;
}

/** Set the inputs of `values` (key → number or text) that the form has. */
export function setValues(form, values) {
  for (const [k, v] of Object.entries(values)) {
    const input = form.querySelector(`#param-${CSS.escape(k)}`);
    if (input) input.value = String(v);
  }
}

/** Every input back to its default. */
export function resetForm(form) {
  for (const input of form.querySelectorAll('input[name]')) input.value = input.dataset.default;
}
