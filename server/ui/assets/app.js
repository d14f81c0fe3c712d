// The browser view of sandpile-server (docs/ui.md). Every page is the same HTML shell; this
// script reads location.pathname and builds the page from the API. Rules that keep it safe:
// every value from the server is put in the page as text (el() below: createElement and text
// nodes, never parsed as markup), an id is used in a path only when it is hexadecimal, plots are
// <img> of blobs (an SVG in an <img> runs no script), and the token lives in sessionStorage
// and travels only in the Authorization header (never in a URL or a cookie).
'use strict';

(() => {
  const TOKEN_KEY = 'sandpile-token';
  const FINAL = new Set(['successful', 'failed', 'dismissed']);
  const STATUSES = ['accepted', 'running', 'successful', 'failed', 'dismissed'];
  const ID = /^[0-9a-f]{1,64}$/;
  const main = document.getElementById('main');
  const notice = document.getElementById('notice');
  let generation = 0;  // bumped at every render: the polls of an older one stop
  let blobs = [];      // object URLs of the plots shown, revoked at the next render
  let draft = '';      // the submit page's text, kept when the token form comes between

  // ---- The DOM, as text only ----------------------------------------------------------
  function el(tag, attrs, ...children) {
    const node = document.createElement(tag);
    for (const [key, value] of Object.entries(attrs || {})) {
      if (value === null || value === undefined || value === false) continue;
      if (key === 'class') node.className = value;
      else node.setAttribute(key, value === true ? '' : String(value));
    }
    for (const child of children.flat()) {
      if (child === null || child === undefined) continue;
      node.append(child instanceof Node ? child : document.createTextNode(String(child)));
    }
    return node;
  }
  const num = (v, digits = 4) => (typeof v === 'number' && Number.isFinite(v) ? String(Number(v.toPrecision(digits))) : '–');
  const pm = (v, e) => (typeof v === 'number' ? num(v) + (typeof e === 'number' ? ' ± ' + num(e, 2) : '') : '–');
  function duration(seconds) {
    if (typeof seconds !== 'number' || !Number.isFinite(seconds) || seconds < 0) return '–';
    if (seconds < 60) return Math.round(seconds) + ' s';
    if (seconds < 3600) return Math.floor(seconds / 60) + ' min ' + Math.round(seconds % 60) + ' s';
    return Math.floor(seconds / 3600) + ' h ' + Math.round((seconds % 3600) / 60) + ' min';
  }
  const idOf = (v) => (typeof v === 'string' && ID.test(v) ? v : null);
  const table = (id, head, rows) =>
    el('table', {id}, el('thead', {}, el('tr', {}, head.map((h) => el('th', {}, h)))), el('tbody', {}, rows));
  const row = (attrs, cells) => el('tr', attrs, cells.map((c) => el('td', {}, c)));
  function showNotice(text) {
    notice.textContent = text;
    notice.hidden = !text;
  }

  // ---- The API, with the token -------------------------------------------------------
  class NeedToken extends Error {}
  class Problem extends Error {
    constructor(status, doc) {
      super((doc && typeof doc.detail === 'string' && doc.detail) || 'HTTP ' + status);
      this.status = status;
      this.doc = doc && typeof doc === 'object' ? doc : {};
    }
  }
  const token = () => sessionStorage.getItem(TOKEN_KEY) || '';
  async function api(path, options = {}) {
    const headers = new Headers(options.headers || {});
    if (token()) headers.set('Authorization', 'Bearer ' + token());
    const response = await fetch(path, {...options, headers, credentials: 'omit', cache: 'no-store', redirect: 'error'});
    if (response.status === 401) throw new NeedToken(await problemOf(response).then((p) => p.message));
    return response;
  }
  async function problemOf(response) {
    let doc = null;
    try { doc = await response.json(); } catch (e) { doc = null; }
    return new Problem(response.status, doc);
  }
  async function getJson(path) {
    const response = await api(path);
    if (!response.ok) throw await problemOf(response);
    return response.json();
  }
  // Every item of a list route, following its "next" links (bounded).
  async function getAll(path, member, pages = 20) {
    const items = [];
    for (let i = 0; i < pages && path; ++i) {
      const doc = await getJson(path);
      if (Array.isArray(doc[member])) items.push(...doc[member]);
      const next = (Array.isArray(doc.links) ? doc.links : []).find((l) => l && l.rel === 'next');
      path = next && typeof next.href === 'string' && next.href.startsWith('/' + member + '?') ? next.href : null;
    }
    return items;
  }

  // The token form: shown on a 401, the token kept for this tab only.
  function askToken(message) {
    const input = el('input', {id: 'token-input', type: 'password', autocomplete: 'off', required: true});
    const form = el('form', {id: 'token-form'},
      el('h1', {}, 'This server needs a token'),
      el('p', {id: 'token-message'}, message || ''),
      el('label', {}, 'Token ', input), ' ', el('button', {id: 'token-submit', type: 'submit'}, 'Use this token'));
    form.addEventListener('submit', (event) => {
      event.preventDefault();
      sessionStorage.setItem(TOKEN_KEY, input.value.trim());
      render();
    });
    main.replaceChildren(form);
    input.focus();
  }

  // A link that downloads with the token when there is one (a plain link cannot send it).
  function download(path, name, label) {
    const a = el('a', {href: path, download: name, class: 'download'}, label);
    a.addEventListener('click', async (event) => {
      if (!token()) return;
      event.preventDefault();
      try {
        const response = await api(path);
        if (!response.ok) throw await problemOf(response);
        const url = URL.createObjectURL(await response.blob());
        const save = el('a', {href: url, download: name});
        document.body.append(save);
        save.click();
        save.remove();
        setTimeout(() => URL.revokeObjectURL(url), 60000);
      } catch (error) {
        failed(error);
      }
    });
    return a;
  }

  // A plot of the server's as an <img> of its SVG, or what the server said instead.
  function plot(path, caption) {
    const figure = el('figure', {class: 'plot', 'data-plot': path}, el('figcaption', {}, caption));
    (async () => {
      try {
        const response = await api(path);
        if (!response.ok) throw await problemOf(response);
        const blob = await response.blob();
        if (blob.type !== 'image/svg+xml') throw new Error('not an SVG: ' + blob.type);
        const url = URL.createObjectURL(blob);
        blobs.push(url);
        figure.prepend(el('img', {src: url, alt: caption}));
      } catch (error) {
        if (error instanceof NeedToken) return failed(error);
        figure.append(el('p', {class: 'unavailable'}, 'not available: ' + error.message));
      }
    })();
    return figure;
  }

  function failed(error) {
    if (error instanceof NeedToken) {
      generation++;
      askToken(error.message);
    } else {
      showNotice(error.message || String(error));
    }
  }

  // Runs step() now and every `every` ms while it returns true and the page is current.
  function poll(step, every) {
    const mine = generation;
    const tick = async () => {
      if (mine !== generation) return;
      let again = false;
      try {
        again = await step();
      } catch (error) {
        if (mine === generation) failed(error);
        return;
      }
      if (again && mine === generation) setTimeout(tick, every);
    };
    tick();
  }

  function cancelButton(path, what, after) {
    const button = el('button', {id: 'cancel', type: 'button'}, 'Cancel this ' + what);
    button.addEventListener('click', async () => {
      button.disabled = true;
      try {
        const response = await api(path, {method: 'DELETE'});
        if (!response.ok) throw await problemOf(response);
        after();
      } catch (error) {
        button.disabled = false;
        failed(error);
      }
    });
    return button;
  }

  const statusCell = (s) => el('span', {class: 'status status-' + (STATUSES.includes(s) ? s : 'unknown')}, String(s));
  const progressCell = (p) => [el('progress', {max: 100, value: typeof p === 'number' ? p : 0}), ' ', num(p, 3) + ' %'];

  // ---- /ui/: jobs and sweeps ---------------------------------------------------------
  function listPage() {
    const wanted = new URLSearchParams(location.search).get('status');
    const status = STATUSES.includes(wanted) ? wanted : '';
    const select = el('select', {id: 'status-filter'}, el('option', {value: ''}, 'every status'),
      STATUSES.map((s) => el('option', {value: s, selected: s === status}, s)));
    select.addEventListener('change', () => location.assign('/ui/' + (select.value ? '?status=' + select.value : '')));
    const sweeps = el('div', {id: 'sweeps'});
    const jobs = el('div', {id: 'jobs'});
    main.replaceChildren(el('h1', {}, 'Jobs and sweeps'), el('label', {}, 'Show ', select),
      el('h2', {}, 'Sweeps'), sweeps, el('h2', {}, 'Jobs'), jobs);
    const newest = (a, b) => String(b.created).localeCompare(String(a.created));
    poll(async () => {
      const [allSweeps, allJobs] = await Promise.all([
        getAll('/sweeps?limit=100', 'sweeps'),
        getAll('/jobs?limit=100' + (status ? '&status=' + status : ''), 'jobs')]);
      const shownSweeps = allSweeps.filter((s) => !status || s.status === status).sort(newest);
      sweeps.replaceChildren(table('sweeps-table', ['created', 'sweep', 'status', 'progress', 'children', 'ETA'],
        shownSweeps.map((s) => {
          const id = idOf(s.sweepID);
          return row({'data-sweep': id}, [String(s.created), id ? el('a', {href: '/ui/sweeps/' + id}, id) : '?',
            statusCell(s.status), progressCell(s.progress), num(s.children), duration(s.eta_seconds)]);
        })));
      jobs.replaceChildren(table('jobs-table', ['created', 'job', 'status', 'progress', 'ETA', 'message'],
        allJobs.sort(newest).map((j) => {
          const id = idOf(j.jobID);
          return row({'data-job': id}, [String(j.created), id ? el('a', {href: '/ui/jobs/' + id}, id) : '?',
            statusCell(j.status), progressCell(j.progress), duration(j.eta_seconds), String(j.message || '')]);
        })));
      return [...allSweeps, ...allJobs].some((x) => !FINAL.has(x.status));
    }, 2000);
  }

  // The status line of a job or a sweep (ids kind-status, kind-progress, kind-progress-text,
  // kind-eta) and its cancel button while it is not final; update(doc) shows a new status.
  function statusLine(kind, base) {
    const status = el('span', {id: kind + '-status'}, '…');
    const bar = el('progress', {id: kind + '-progress', max: 100, value: 0});
    const percent = el('span', {id: kind + '-progress-text'});
    const eta = el('span', {id: kind + '-eta'}, '–');
    const actions = el('p', {id: kind + '-actions'});
    let shown = '';
    return {
      line: el('p', {}, 'Status ', status, ' ', bar, ' ', percent, ' · ETA ', eta),
      actions,
      update(doc) {
        status.replaceChildren(statusCell(doc.status));
        bar.value = typeof doc.progress === 'number' ? doc.progress : 0;
        percent.textContent = num(doc.progress, 3) + ' %';
        eta.textContent = duration(doc.eta_seconds);
        if (shown === doc.status) return false;
        shown = doc.status;
        actions.replaceChildren(FINAL.has(doc.status) ? '' : cancelButton(base, kind, () => {}));
        return true;
      },
    };
  }

  // ---- /ui/jobs/{id} -----------------------------------------------------------------
  function resultRows(r) {
    const rows = [];
    const add = (name, value) => rows.push(row({'data-result': name}, [name, value]));
    const alpha = (a) => (a ? pm(a.value, a.stderr) + ' (' + String(a.stderr_method || '') + ', ' + num(a.segments_fitted ?? a.segments) + ' segments)' : '–');
    add('α (x_top)', alpha(r.alpha));
    add('α_K', alpha(r.alpha_K));
    if (r.alpha_phi) add('α_φ', alpha(r.alpha_phi));
    if (r.alpha_theta) add('α_θ', alpha(r.alpha_theta));
    const ta = r.T_a || {};
    add('T_a', pm(ta.value, ta.stderr) + ' (' + num(ta.count) + ' avalanches, ' + num(ta.censored) + ' cut)');
    if (r.T_a_deflickered) add('T_a de-flickered', pm(r.T_a_deflickered.value, r.T_a_deflickered.stderr));
    const fw = r.f_w || {};
    add('f(w)', num(fw.mean) + ' (left ' + num(fw.left) + ', right ' + num(fw.right) + ')');
    add('T_s', num(r.T_s));
    add('T*', num(r.T_star));
    add('T_s / T_a', num(r.Ts_over_Ta));
    const m = r.modes || {};
    add('modes', 'left ' + num(m.left, 3) + ', right ' + num(m.right, 3) + ', competitive ' + num(m.competitive, 3));
    const c = r.contact || {};
    add('calibration', 'restitution pair ' + num(c.restitution_pair) + ' (closed form ' + num(c.restitution_pair_closed_form) +
      '), table ' + num(c.restitution_table) + ' (' + num(c.restitution_table_closed_form) + '), contact time ' +
      num(c.contact_time) + ', dt stable ' + num(c.dt_stable));
    add('particles', num(r.particles) + ' (' + num(r.fed) + ' fed, ' + num(r.removed) + ' removed)');
    add('simulated time', num(r.sim_time) + ' in ' + duration(r.run_seconds));
    return rows;
  }

  function jobPage(id) {
    const base = '/jobs/' + id;
    const line = statusLine('job', base);
    const facts = el('p', {id: 'job-facts'});
    const message = el('p', {id: 'job-message'});
    const spec = el('pre', {id: 'job-spec'}, '…');
    const results = el('section', {id: 'job-results'});
    main.replaceChildren(el('h1', {}, 'Job ', el('code', {}, id)),
      line.line, facts, message, line.actions, results, el('h2', {}, 'Spec'), spec);
    getJson(base + '/spec').then((s) => { spec.textContent = JSON.stringify(s, null, 2); }).catch((e) => {
      if (e instanceof NeedToken) failed(e); else spec.textContent = 'not available: ' + e.message;
    });
    poll(async () => {
      const job = await getJson(base);
      const changed = line.update(job);
      facts.textContent = 'simulated time ' + num(job.sim_time) + ' · ' + num(job.steps_per_second, 3) +
        ' steps/s · created ' + String(job.created) + (job.finished ? ' · finished ' + String(job.finished) : '');
      message.textContent = String(job.message || '');
      if (changed && job.status === 'successful') await showResults(base, id, results);
      return !FINAL.has(job.status);
    }, 500);
  }

  async function showResults(base, id, section) {
    const r = await getJson(base + '/results');
    const plots = [plot(base + '/spectrum.svg', 'S(f) of x_top with its fit'),
      plot(base + '/series.svg?channel=x_top', 'x_top(t)'),
      plot(base + '/series.svg?channel=k_l', 'k_l(t)'), plot(base + '/series.svg?channel=k_r', 'k_r(t)')];
    const profile = r.spec && r.spec.observables && r.spec.observables.kinetic_energy_profile === true;
    if (profile) plots.push(plot(base + '/kinetic-energy.svg?scale=log', 'kinetic energy over x and t (log scale)'));
    const files = [download(base + '/results', id + '-results.json', 'results.json'),
      download(base + '/series', id + '-series.csv', 'series.csv'),
      download(base + '/series?format=json', id + '-series.json', 'series.json'),
      download(base + '/spectrum', id + '-spectrum.csv', 'spectrum.csv'),
      download(base + '/spectrum?format=json', id + '-spectrum.json', 'spectrum.json')];
    if (profile) files.push(download(base + '/kinetic-energy', id + '-kinetic-energy.csv', 'kinetic-energy.csv'));
    if (r.mode_memory) {
      files.push(download(base + '/mode-memory', id + '-mode-memory.csv', 'mode-memory.csv'),
        download(base + '/mode-memory-cycles', id + '-mode-memory-cycles.csv', 'mode-memory-cycles.csv'));
    }
    section.replaceChildren(el('h2', {}, 'Results'), table('results', ['quantity', 'value'], resultRows(r)),
      el('h2', {}, 'Plots'), el('div', {id: 'plots', class: 'plots'}, plots),
      el('h2', {}, 'Downloads'), el('ul', {id: 'downloads'}, files.map((a) => el('li', {}, a))));
  }

  // ---- /ui/sweeps/{id} ---------------------------------------------------------------
  function sweepPage(id) {
    const base = '/sweeps/' + id;
    const line = statusLine('sweep', base);
    const facts = el('p', {id: 'sweep-facts'});
    const grid = el('section', {id: 'sweep-grid'});
    const children = el('section', {id: 'sweep-children'});
    const plots = el('div', {id: 'plots', class: 'plots'}, plot(base + '/alpha.svg', 'α(T)'),
      plot(base + '/alpha-vs-ratio.svg', 'α(T / T*)'));
    const files = el('ul', {id: 'downloads'}, [download(base + '/results?format=csv', id + '-table.csv', 'table.csv'),
      download(base + '/results?format=json', id + '-table.json', 'table.json'),
      download(base, id + '-sweep.json', 'sweep.json')].map((a) => el('li', {}, a)));
    main.replaceChildren(el('h1', {}, 'Sweep ', el('code', {}, id)),
      line.line, facts, line.actions, el('h2', {}, 'Grid'), grid, el('h2', {}, 'Plots'), plots, el('h2', {}, 'Children'), children,
      el('h2', {}, 'Downloads'), files);
    let counted = '';
    poll(async () => {
      const sweep = await getJson(base);
      line.update(sweep);
      const e = sweep.estimate || {};
      facts.textContent = num(sweep.points) + ' points × ' + num(sweep.replicas) + ' replicas = ' + num(sweep.children) +
        ' children · estimate ' + num(e.cpu_hours, 3) + ' CPU-hours, ' + duration(e.wall_seconds) + ' of wall time (' +
        String(e.rate_source || '') + ')';
      const counts = JSON.stringify(sweep.counts);
      if (counts !== counted) {  // the table and plots change only when a child ends
        counted = counts;
        const pooled = await getJson(base + '/results?format=json');
        showGrid(pooled, grid);
        if (FINAL.has(sweep.status)) {
          plots.replaceChildren(plot(base + '/alpha.svg', 'α(T)'), plot(base + '/alpha-vs-ratio.svg', 'α(T / T*)'));
        }
        await showChildren(base, id, pooled, children);
      } else if (!FINAL.has(sweep.status)) {
        await showChildren(base, id, null, children);
      }
      return !FINAL.has(sweep.status);
    }, 1000);
  }

  let pointOfJob = new Map();
  function showGrid(doc, section) {
    const axes = Array.isArray(doc.axes) ? doc.axes.map(String) : [];
    const rows = Array.isArray(doc.rows) ? doc.rows : [];
    pointOfJob = new Map();
    for (const r of rows) for (const j of Array.isArray(r.jobs) ? r.jobs : []) pointOfJob.set(j, r);
    const params = (r) => axes.map((a) => num(r.parameters ? r.parameters[a] : null));
    section.replaceChildren(table('grid-table',
      [...axes, 'replicas done', 'α', 'α_K', 'T_a', 'f(w)', 'T_s', 'T*', 'T / T*'],
      rows.map((r) => row({'data-point': num(r.point)}, [...params(r),
        num(r.replicas_successful) + ' / ' + num(r.replicas),
        pm(r.alpha && r.alpha.value, r.alpha && r.alpha.stderr), pm(r.alpha_K && r.alpha_K.value, r.alpha_K && r.alpha_K.stderr),
        pm(r.T_a && r.T_a.value, r.T_a && r.T_a.stderr), pm(r.f_w && r.f_w.value, r.f_w && r.f_w.stderr),
        num(r.T_s), num(r.T_star), num(r.T_over_T_star)]))),
      doc.complete === true ? '' : el('p', {}, 'Pooled over the replicas finished so far.'));
    section.axes = axes;
  }

  async function showChildren(base, id, doc, section) {
    const jobs = await getAll('/jobs?sweep=' + id + '&limit=100', 'jobs');
    const axes = (doc && Array.isArray(doc.axes)) ? doc.axes.map(String) : (section.axes || []);
    section.axes = axes;
    section.replaceChildren(table('children-table', ['job', 'point', 'status', 'progress', 'ETA', 'message'],
      jobs.map((j) => {
        const jid = idOf(j.jobID);
        const point = pointOfJob.get(j.jobID);
        const where = point && point.parameters ? axes.map((a) => a + ' = ' + num(point.parameters[a])).join(', ') : '';
        return row({'data-job': jid}, [jid ? el('a', {href: '/ui/jobs/' + jid}, jid) : '?', where,
          statusCell(j.status), progressCell(j.progress), duration(j.eta_seconds), String(j.message || '')]);
      })));
  }

  // ---- /ui/submit --------------------------------------------------------------------
  function submitPage() {
    const picker = el('select', {id: 'example'}, el('option', {value: ''}, 'an example of api/examples/…'));
    const text = el('textarea', {id: 'spec-text', rows: 24, cols: 90, spellcheck: 'false'});
    text.value = draft;
    text.addEventListener('input', () => { draft = text.value; });
    const dry = el('input', {id: 'dry-run', type: 'checkbox'});
    const send = el('button', {id: 'submit', type: 'button'}, 'Submit');
    const answer = el('section', {id: 'submit-answer'});
    main.replaceChildren(el('h1', {}, 'Submit a job or a sweep'),
      el('p', {}, 'Paste a job spec (api/job-spec.schema.json) or a sweep request (api/sweep.schema.json, with "grid"), or start from ', picker, '.'),
      text, el('p', {}, send, ' ', el('label', {}, dry, ' sweeps: dry run (the estimate only)')), answer);
    let examples = {};
    fetch('/ui/examples.json', {credentials: 'omit'}).then((r) => r.json()).then((doc) => {
      examples = doc && typeof doc === 'object' ? doc : {};
      for (const name of Object.keys(examples).sort()) picker.append(el('option', {value: name}, name));
    }).catch(failed);
    picker.addEventListener('change', () => {
      if (Object.hasOwn(examples, picker.value)) draft = text.value = JSON.stringify(examples[picker.value], null, 2);
    });
    send.addEventListener('click', async () => {
      let sweep = false;
      try { const doc = JSON.parse(text.value); sweep = doc !== null && typeof doc === 'object' && 'grid' in doc; } catch (e) { sweep = false; }
      draft = text.value;
      const path = sweep ? '/sweeps' + (dry.checked ? '?dry_run=true' : '') : '/jobs';
      send.disabled = true;
      try {
        const response = await api(path, {method: 'POST', headers: {'Content-Type': 'application/json'}, body: text.value});
        if (!response.ok) throw await problemOf(response);
        const doc = await response.json();
        const id = idOf(sweep ? doc.sweepID : doc.jobID);
        if (response.status === 201 && id) return location.assign((sweep ? '/ui/sweeps/' : '/ui/jobs/') + id);
        answer.replaceChildren(el('h2', {}, 'Estimate'), el('pre', {id: 'estimate'}, JSON.stringify(doc.estimate ?? doc, null, 2)));
      } catch (error) {
        if (!(error instanceof Problem)) return failed(error);
        const errors = Array.isArray(error.doc.errors) ? error.doc.errors : [];
        answer.replaceChildren(el('h2', {id: 'problem-title'}, String(error.doc.title || 'HTTP ' + error.status) + ' (' + error.status + ')'),
          el('p', {id: 'problem-detail'}, error.message),
          errors.length ? table('field-errors', ['field', 'value', 'allowed'],
            errors.map((e) => row({}, [String(e.path ?? ''), String(e.value ?? ''), String(e.allowed ?? '')]))) : '');
      } finally {
        send.disabled = false;
      }
    });
  }

  // ---- Dispatch ----------------------------------------------------------------------
  function render() {
    generation++;
    for (const url of blobs) URL.revokeObjectURL(url);
    blobs = [];
    showNotice('');
    document.getElementById('forget-token').hidden = !token();
    const path = location.pathname;
    let m;
    if (path === '/ui' || path === '/ui/') listPage();
    else if ((m = /^\/ui\/jobs\/([0-9a-f]{1,64})$/.exec(path))) jobPage(m[1]);
    else if ((m = /^\/ui\/sweeps\/([0-9a-f]{1,64})$/.exec(path))) sweepPage(m[1]);
    else if (path === '/ui/submit') submitPage();
    else main.replaceChildren(el('p', {}, 'No such page.'));
  }
  document.getElementById('forget-token').addEventListener('click', () => {
    sessionStorage.removeItem(TOKEN_KEY);
    render();
  });
  render();
})();
