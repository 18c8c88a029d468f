// The scenario in the page's address: `?model=NAME&KEY=VALUE&…`, every parameter of the form,
// so that a link reproduces the run. Values are kept as the text typed.

/** `{model, values}` of the query string `search` (model null when absent). */
export function readQuery(search = location.search) {
  const q = new URLSearchParams(search);
  const values = {};
  let model = null;
  for (const [k, v] of q) {
    if (k === 'model') model = v;
    else values[k] = v;
  }
  return { model, values };
}

/** The query string of `model` and `values`, model first, in the form's order. */
export function queryOf(model, values) {
  const q = new URLSearchParams();
  q.set('model', model);
  for (const [k, v] of Object.entries(values)) q.set(k, String(v).trim());
  return `?${q}`;
}

/** Replace the address (no new history entry) with the scenario's; returns the full URL. */
export function writeQuery(model, values) {
  const url = `${location.pathname}${queryOf(model, values)}`;
  history.replaceState(null, '', url);
  return location.href;
}
