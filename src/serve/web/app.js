// sg3d serve: the page (docs/SERVE.md). One script, no framework; every view reads the JSON API
// under /api/ and every edit posts to it with this run's token.
'use strict';

const params = new URLSearchParams(location.search);
if (params.get('token')) sessionStorage.setItem('sg3d-token', params.get('token'));
const token = () => sessionStorage.getItem('sg3d-token') || '';
const main = document.getElementById('main');
const tip = document.getElementById('tip');
let overview = null;
let vocabulary = null;

async function api(path) {
  const r = await fetch('/api/' + path);
  const j = await r.json();
  if (!r.ok) throw new Error(j.error || ('HTTP ' + r.status));
  return j;
}

async function post(path, body) {
  const r = await fetch('/api/' + path, {
    method: 'POST',
    headers: {'Content-Type': 'application/json', 'X-SG3D-Token': token()},
    body: JSON.stringify(body),
  });
  const j = await r.json();
  if (!r.ok) throw new Error(j.error || ('HTTP ' + r.status));
  return j;
}

// Elements: el('a', {href: '#/'}, 'text', child, ...).
function el(tag, attrs, ...children) {
  const svg = ['svg', 'g', 'path', 'polygon', 'rect', 'circle', 'line', 'text'].includes(tag);
  const e = svg ? document.createElementNS('http://www.w3.org/2000/svg', tag)
                : document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else if (v !== null && v !== undefined && v !== false) e.setAttribute(k, v);
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined) continue;
    e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return e;
}

const link = (href, text) => el('a', {href}, text);
const fmt = v => v === null || v === undefined ? '—'
  : typeof v === 'number' ? (Number.isInteger(v) ? String(v) : v.toFixed(3)) : String(v);

// A table of rows (objects) with the given columns; cell(row, key) may return an element.
function table(rows, columns, cell) {
  return el('table', {},
    el('tr', {}, columns.map(c => el('th', {}, c))),
    rows.map(r => el('tr', {}, columns.map(c => {
      const v = cell ? cell(r, c) : undefined;
      const value = v === undefined ? fmt(r[c]) : v;
      return el('td', {class: typeof r[c] === 'number' && v === undefined ? 'num' : null}, value);
    }))));
}

function facts(row) {
  return el('table', {}, Object.entries(row).map(([k, v]) => el('tr', {}, el('th', {}, k),
    el('td', {}, fmt(v)))));
}

function showTip(ev, text) {
  tip.hidden = false;
  tip.textContent = text;
  tip.style.left = (ev.clientX + 12) + 'px';
  tip.style.top = (ev.clientY + 12) + 'px';
}
const hideTip = () => { tip.hidden = true; };

function progressLine() {
  const p = overview.progress;
  document.getElementById('progress').textContent =
    `verified: objects ${p.objects_reviewed}/${p.objects} (${p.objects_accepted} accepted, ` +
    `${p.objects_rejected} rejected) · rooms set ${p.rooms_set}/${p.rooms}` +
    (overview.edit ? ' · editing' : ' · read-only');
}

async function refreshOverview() {
  overview = await api('overview');
  progressLine();
}

// ---- Views ----------------------------------------------------------------------------------

async function viewOverview() {
  const o = overview;
  const b = o.building || {};
  return [
    el('h1', {}, b.name || 'building'),
    el('div', {class: 'cols'},
      el('div', {}, el('h2', {}, 'Building'), facts(b)),
      el('div', {},
        el('h2', {}, 'Floors'),
        table(o.floors, ['number', 'z_floor', 'z_ceiling', 'rooms'],
              (r, c) => c === 'number' ? link('#/plan/' + r.number, 'floor ' + r.number) : undefined),
        el('h2', {}, 'Rooms by category'),
        table(o.rooms_by_category, ['category', 'rooms']),
        el('h2', {}, 'Objects by class'),
        table(o.objects_by_class, ['class', 'objects', 'accepted', 'rejected'])),
      el('div', {}, el('h2', {}, 'Stage history'),
        table(o.stages, ['id', 'stage', 'finished_at', 'rows_written', 'message', 'cleared_by']))),
  ];
}

async function viewPlan(number) {
  const p = await api('plan/' + number);
  const [x0, y0, x1, y1] = p.bounds;
  const m = 0.5;
  // The server's paths are in world metres with y negated: north is up.
  const X = x => x.toFixed(2);
  const Y = y => (-y).toFixed(2);
  const w = x1 - x0 + 2 * m, h = y1 - y0 + 2 * m;
  const svg = el('svg', {class: 'plan', viewBox: `${x0 - m} ${-y1 - m} ${w} ${h}`, id: 'plan'});
  const go = href => () => { hideTip(); location.hash = href; };
  for (const r of p.rooms) {
    svg.append(el('path', {class: 'room', d: r.floor_path, fill: r.colour, 'data-room': r.id,
      'fill-rule': 'evenodd',
      onmousemove: ev => showTip(ev, `${r.name}: ${r.category || '?'}` +
        (r.confidence !== null ? ` (${r.confidence.toFixed(2)})` : '')),
      onmouseleave: hideTip, onclick: go('#/room/' + r.id)}));
  }
  for (const r of p.rooms) {
    if (r.wall_path) svg.append(el('path', {class: 'wall', d: r.wall_path, 'fill-rule': 'evenodd'}));
  }
  for (const o of p.objects) {
    let pts = '';
    for (let i = 0; i < o.corners.length; i += 2) pts += `${X(o.corners[i])},${Y(o.corners[i + 1])} `;
    svg.append(el('polygon', {class: 'object', points: pts, fill: o.colour, stroke: o.colour,
      'stroke-width': 0.04, 'data-object': o.id,
      onmousemove: ev => showTip(ev, `${o.class} #${o.id}`), onmouseleave: hideTip,
      onclick: go('#/object/' + o.id)}));
  }
  for (const c of p.cameras) {
    svg.append(el('line', {class: 'heading', x1: X(c.at[0]), y1: Y(c.at[1]),
      x2: X(c.at[0] + 0.4 * c.forward[0]), y2: Y(c.at[1] + 0.4 * c.forward[1]), 'stroke-width': 0.05}));
    svg.append(el('circle', {class: 'camera', cx: X(c.at[0]), cy: Y(c.at[1]), r: 0.12,
      'data-camera': c.id, onmousemove: ev => showTip(ev, c.name), onmouseleave: hideTip,
      onclick: go('#/camera/' + c.id)}));
  }
  // Labels, most important first: rooms, then objects by plan area (largest first). Once the
  // plan is on the page, a label that would overlap one placed before it is hidden (its object
  // still names itself on hover), so no two labels ever overlap.
  const labels = [];
  for (const r of p.rooms) {
    if (!r.label_at) continue;
    labels.push(el('text', {x: X(r.label_at[0]), y: Y(r.label_at[1]), 'font-size': 0.28,
      'text-anchor': 'middle', class: 'label'}, `${r.name}: ${r.category || '?'}`));
  }
  const area = o => {
    let a = 0;
    for (let i = 0; i < o.corners.length; i += 2) {
      const j = (i + 2) % o.corners.length;
      a += o.corners[i] * o.corners[j + 1] - o.corners[j] * o.corners[i + 1];
    }
    return Math.abs(a) / 2;
  };
  for (const o of [...p.objects].sort((a, b) => area(b) - area(a))) {
    labels.push(el('text', {x: X(o.centre[0]), y: Y(o.centre[1]), 'font-size': 0.16,
      'text-anchor': 'middle', class: 'label', 'data-label-object': o.id}, o.class));
  }
  svg.append(...labels);
  const declutter = () => {
    if (!svg.isConnected) return requestAnimationFrame(declutter);
    const kept = [];
    let hidden = 0;
    for (const t of labels) {
      const b = t.getBBox();
      if (kept.some(k => b.x < k.x + k.width && k.x < b.x + b.width &&
                         b.y < k.y + k.height && k.y < b.y + b.height)) {
        t.style.display = 'none';
        ++hidden;
      } else {
        kept.push(b);
      }
    }
    svg.dataset.hiddenLabels = hidden;
  };
  requestAnimationFrame(declutter);
  // Zoom with the wheel about the pointer, pan by dragging.
  let vb = [x0 - m, -y1 - m, w, h], drag = null;
  const setVb = () => svg.setAttribute('viewBox', vb.join(' '));
  svg.addEventListener('wheel', ev => {
    ev.preventDefault();
    const r = svg.getBoundingClientRect();
    const fx = (ev.clientX - r.left) / r.width, fy = (ev.clientY - r.top) / r.height;
    const k = ev.deltaY > 0 ? 1.15 : 1 / 1.15;
    const nw = vb[2] * k, nh = vb[3] * k;
    vb = [vb[0] + (vb[2] - nw) * fx, vb[1] + (vb[3] - nh) * fy, nw, nh];
    setVb();
  }, {passive: false});
  svg.addEventListener('mousedown', ev => { drag = [ev.clientX, ev.clientY, vb[0], vb[1]]; });
  window.addEventListener('mouseup', () => { drag = null; });
  svg.addEventListener('mousemove', ev => {
    if (!drag) return;
    const r = svg.getBoundingClientRect();
    vb[0] = drag[2] - (ev.clientX - drag[0]) * vb[2] / r.width;
    vb[1] = drag[3] - (ev.clientY - drag[1]) * vb[3] / r.height;
    setVb();
  });
  const floors = overview.floors.map(f => link('#/plan/' + f.number, 'floor ' + f.number));
  // What each mark is, drawn with the plan's own classes.
  const swatch = (...marks) => el('svg', {viewBox: '0 0 1 1', class: 'plan swatch'}, ...marks);
  const key = (mark, text) => el('span', {class: 'key'}, mark, ' ' + text);
  const legend = el('div', {class: 'legend muted', id: 'plan-legend'},
    key(swatch(el('rect', {class: 'room', x: 0, y: 0, width: 1, height: 1, fill: '#9fd99a'})),
        'a room\'s floor as scanned, a colour per room; white gaps are where the scan has no floor (holes, floor it never saw; seams under 2 cm close)'),
    key(swatch(el('rect', {class: 'wall', x: 0, y: 0.38, width: 1, height: 0.25})), 'walls'),
    key(swatch(el('rect', {class: 'object', x: 0.1, y: 0.1, width: 0.8, height: 0.8,
                           fill: '#3a7bd5', stroke: '#3a7bd5', 'stroke-width': 0.12})),
        'an object\'s footprint (its oriented box), a colour per object; a label that would cover another is hidden, hover names it'),
    key(swatch(el('line', {class: 'heading', x1: 0.35, y1: 0.65, x2: 0.95, y2: 0.2, 'stroke-width': 0.12}),
               el('circle', {class: 'camera', cx: 0.35, cy: 0.65, r: 0.28})),
        'a panorama and its heading'));
  return [el('h1', {}, `${p.building}: floor ${p.number}`),
          el('div', {class: 'toolbar'}, floors, el('span', {class: 'muted'},
            ' wheel: zoom · drag: pan · click a room, object or camera')), svg, legend];
}

// Paints uncompressed COCO counts (column-major runs from background) into RGBA `data`.
// Paints a column-major mask's pixels over `data`; returns the mean of its pixels ([x, y]), or
// null for an empty mask, where a label may go.
function paintCounts(data, width, height, counts, rgb, alpha) {
  let p = 0, n = 0, sx = 0, sy = 0;
  for (let i = 0; i < counts.length; i++) {
    if (i % 2 === 1) {
      for (let k = p; k < p + counts[i]; k++) {
        const x = Math.floor(k / height), y = k % height, o = 4 * (y * width + x);
        data[o] = (1 - alpha) * data[o] + alpha * rgb[0];
        data[o + 1] = (1 - alpha) * data[o + 1] + alpha * rgb[1];
        data[o + 2] = (1 - alpha) * data[o + 2] + alpha * rgb[2];
        n++, sx += x, sy += y;
      }
    }
    p += counts[i];
  }
  return n ? [sx / n, sy / n] : null;
}

// A class name at (x, y) of a canvas, dark on a light halo so that it reads on any image.
function labelAt(ctx, text, x, y) {
  ctx.font = '13px sans-serif';
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  ctx.lineWidth = 3;
  ctx.strokeStyle = 'rgba(255, 255, 255, 0.85)';
  ctx.strokeText(text, x, y);
  ctx.fillStyle = '#111';
  ctx.fillText(text, x, y);
}

function labelCounts(labels, height, counts, value) {
  let p = 0;
  for (let i = 0; i < counts.length; i++) {
    if (i % 2 === 1) {
      for (let k = p; k < p + counts[i]; k++) {
        const x = Math.floor(k / height), y = k % height;
        labels[y * (labels.length / height) + x] = value;
      }
    }
    p += counts[i];
  }
}

const hue = k => {
  const h = (k * 137.508) % 360 / 60, c = 255, x = c * (1 - Math.abs(h % 2 - 1));
  return [[c, x, 0], [x, c, 0], [0, c, x], [0, x, c], [x, 0, c], [c, 0, x]][Math.floor(h) % 6];
};

// How well a camera's pose fits the mesh (sg3d check), fetched after the page is up: where
// it is off, every mask drawn on the image sits shifted against it.
function registration(id) {
  const line = el('div', {id: 'registration', class: 'muted'}, 'registration: checking…');
  api(`cameras/${id}/check`)
      .then(c => {
        let text = `registration: the image's edges say the ${c.pose} pose is off by ` +
            `${c.misalignment_deg.toFixed(2)}° (${c.misalignment_px.toFixed(1)} px)`;
        if (c.depth_pixels > 0) {
          text += `; its depth image is ${(100 * c.depth_median_m).toFixed(1)} cm from the mesh ` +
              `(median), ${Math.round(100 * c.depth_within_5cm)} % of it within 5 cm`;
        } else if (c.depth_note) {
          text += `; depth ${c.depth_note}`;
        }
        if (c.flagged) {
          text += ' — flagged: masks may sit shifted against the image (sg3d check)';
          line.className = 'warning';
        }
        line.textContent = text;
        line.dataset.flagged = c.flagged ? 'yes' : 'no';
      })
      .catch(e => {
        line.textContent = 'registration: not checked (' + e.message + ')';
      });
  return line;
}

async function viewCamera(id) {
  const cam = await api('cameras/' + id);
  const c = cam.camera;
  const out = [el('h1', {}, `camera ${c.name} (#${c.id})`)];
  const stages = cam.stages.map(s => s.stage);
  let stage = stages.includes('project') ? 'project' : stages[0];
  const canvas = el('canvas', {id: 'pano', width: c.width, height: c.height});
  const info = el('div', {class: 'muted'});
  const toolbar = el('div', {class: 'toolbar'});
  const img = new Image();
  let instances = [], labels = null;
  const draw = () => {
    const ctx = canvas.getContext('2d', {willReadFrequently: true});
    ctx.drawImage(img, 0, 0, c.width, c.height);
    const frame = ctx.getImageData(0, 0, c.width, c.height);
    labels = new Int32Array(c.width * c.height).fill(-1);
    instances.forEach((inst, k) => {
      paintCounts(frame.data, c.width, c.height, inst.counts, hue(inst.object_id || k + 1), 0.45);
      labelCounts(labels, c.height, inst.counts, k);
    });
    ctx.putImageData(frame, 0, 0);
    document.body.dataset.pano = `camera ${id} ${stage}`;
  };
  const load = async () => {
    instances = stage ? (await api(`cameras/${id}/instances?stage=${stage}`)).instances : [];
    info.textContent = `${instances.length} instances of stage ${stage || '(none)'}; ` +
      'click one to open its object';
    for (const b of toolbar.children) b.classList.toggle('on', b.textContent === stage);
    if (img.complete && img.naturalWidth) draw();
  };
  for (const s of stages) {
    toolbar.append(el('button', {onclick: () => { stage = s; load(); }}, s));
  }
  img.onload = draw;
  img.src = `/api/cameras/${id}/image`;
  canvas.addEventListener('mousemove', ev => {
    const r = canvas.getBoundingClientRect();
    const x = Math.floor((ev.clientX - r.left) * c.width / r.width);
    const y = Math.floor((ev.clientY - r.top) * c.height / r.height);
    const k = labels ? labels[y * c.width + x] : -1;
    if (k >= 0) showTip(ev, `${instances[k].class} #${instances[k].object_id} ` +
                             `(${fmt(instances[k].score)})`);
    else hideTip();
  });
  canvas.addEventListener('mouseleave', hideTip);
  canvas.addEventListener('click', ev => {
    const r = canvas.getBoundingClientRect();
    const x = Math.floor((ev.clientX - r.left) * c.width / r.width);
    const y = Math.floor((ev.clientY - r.top) * c.height / r.height);
    const k = labels ? labels[y * c.width + x] : -1;
    if (k >= 0 && instances[k].object_id) { hideTip(); location.hash = '#/object/' + instances[k].object_id; }
  });
  out.push(toolbar, canvas, info, registration(id));
  await load();
  if (c.projection === 'equirectangular') {
    out.push(el('div', {}, link(`#/missing/${id}/0`, 'add missing objects: its five views…')));
    out.push(...pinholeView(id));
  }
  out.push(el('h2', {}, 'Camera'), facts(c));
  return out;
}

// Any pinhole view at the panorama's centre, with the query layer's masks.
function pinholeView(id) {
  const inputs = {};
  const input = (name, value, min, max) => el('label', {}, `${name} `,
    inputs[name] = el('input', {type: 'number', id: 'view-' + name, value, min, max, step: 1}));
  const canvas = el('canvas', {id: 'view', width: 480, height: 480});
  const list = el('div', {});
  const mode = el('select', {id: 'view-mode'}, el('option', {value: 'visible'}, 'visible masks'),
    el('option', {value: 'amodal'}, 'amodal masks'));
  const show = async () => {
    const q = ['yaw', 'pitch', 'fov', 'size'].map(k => `${k}=${inputs[k].value}`);
    const v = await api(`cameras/${id}/view?${q.join('&')}`);
    canvas.width = v.width;
    canvas.height = v.height;
    const img = new Image();
    img.onload = () => {
      const ctx = canvas.getContext('2d', {willReadFrequently: true});
      ctx.drawImage(img, 0, 0);
      const frame = ctx.getImageData(0, 0, v.width, v.height);
      const at = v.objects.map(o => paintCounts(frame.data, v.width, v.height, o[mode.value], o.colour, 0.45));
      ctx.putImageData(frame, 0, 0);
      v.objects.forEach((o, k) => at[k] && labelAt(ctx, o.class, at[k][0], at[k][1]));
      document.body.dataset.view = `camera ${id} ${v.yaw} ${v.pitch} ${v.fov}`;
    };
    img.src = v.image;
    list.replaceChildren(table(v.objects, ['id', 'class', 'visible_pixels', 'amodal_pixels',
      'occluded_fraction'], (r, c) => c === 'id' ? link('#/object/' + r.id, '#' + r.id) : undefined));
  };
  const out = [el('h2', {}, 'Pinhole view at this camera'),
          el('div', {class: 'toolbar'}, input('yaw', 0, -180, 180), input('pitch', 0, -89, 89),
             input('fov', 90, 10, 150), input('size', 480, 32, 1600), mode,
             el('button', {id: 'view-show', onclick: show}, 'show')),
          el('div', {class: 'cols'}, canvas, list)];
  mode.addEventListener('change', show);
  show().catch(e => list.replaceChildren(el('span', {class: 'error'}, e.message)));  // drawn on load
  return out;
}

// An edit control: a select of `values` (or a text input) and a button that posts the change.
// A column that may be unknown (all but the class) offers '—', which clears it (null).
function editor(nodeType, id, key, current, values) {
  if (!overview.edit) return null;
  const nullable = key !== 'class';
  const options = values && nullable ? [''].concat(values) : values;
  const control = values
    ? el('select', {id: `edit-${key}`}, options.map(v => el('option', {value: v,
        selected: v === (current === null || current === undefined ? '' : current) ? 'selected' : null},
        v === '' ? '—' : v)))
    : el('input', {id: `edit-${key}`, value: current || ''});
  const status = el('span', {class: 'muted'});
  const button = el('button', {id: `save-${key}`, onclick: async () => {
    try {
      const value = control.value === '' && nullable ? null : control.value;
      await post('edit', {node_type: nodeType, id, key, value});
      status.textContent = 'saved';
      await refreshOverview();
      route();
    } catch (e) { status.textContent = e.message; status.className = 'error'; }
  }}, 'set');
  return el('div', {}, el('label', {}, key + ' '), control, button, status);
}

// A merge control: pick another node (nearest first) to merge into this one; the attributes and
// relations stages run again on the server, and the page shows the united node.
function merger(nodeType, id, nearby, describe) {
  if (!overview.edit || !nearby.length) return null;
  // Nothing is chosen at first: a merge is one click from done, so it must be asked for.
  const control = el('select', {id: 'merge-with'},
    [el('option', {value: '', selected: true, disabled: true}, 'choose…'),
     ...nearby.map(n => el('option', {value: n.id}, describe(n)))]);
  const status = el('span', {class: 'muted'});
  const button = el('button', {id: 'merge', onclick: async () => {
    if (control.value === '') {
      status.textContent = 'choose what to merge into this first';
      return;
    }
    const other = Number(control.value);
    try {
      status.textContent = 'merging…';
      await post('merge', {node_type: nodeType, kept: id, merged: other});
      await refreshOverview();
      route();
    } catch (e) { status.textContent = e.message; status.className = 'error'; }
  }}, 'merge into this');
  return el('div', {}, el('label', {}, 'merge '), control, button, status);
}

// A table of manual changes with an undo button each (with --edit); `nodeType` names their
// table, or null for rows of several tables (their table_name and row_id are shown).
function changes(rows, nodeType) {
  const columns = nodeType ? ['id', 'column', 'old_value', 'new_value', 'changed_by', 'changed_at', '']
    : ['id', 'table_name', 'row_id', 'column', 'old_value', 'new_value', 'changed_by', 'changed_at', ''];
  return table(
      rows, columns,
      (r, c) => c === 'row_id' && !nodeType && ['object', 'room', 'camera'].includes(r.table_name) ?
          link(`#/${r.table_name}/` + r.row_id, '#' + r.row_id) :
          (r.column === 'merge' || r.column === 'split') &&
              (c === 'old_value' || c === 'new_value') && r[c] !== null ?
          link(
              `#/${nodeType || r.table_name}/` + r[c],
              `#${r[c]} ${r.column === 'merge' ? 'merged' : 'split off'}`) :
          c !== ''      ? undefined :
          overview.edit ? el('button', {
            class: 'undo',
            id: 'undo-' + r.id,
            onclick: async ev => {
              try {
                await post('undo', {change: r.id});
                await refreshOverview();
                route();
              } catch (e) {
                ev.target.replaceWith(el('span', {class: 'error'}, e.message));
              }
            }
          },
                             'undo') :
                          '');
}

// Column-major COCO counts (from background) into a row-major 0/1 mask of width × height.
function countsToMask(counts, width, height) {
  const mask = new Uint8Array(width * height);
  let p = 0;
  for (let i = 0; i < counts.length; i++) {
    if (i % 2 === 1) {
      for (let k = p; k < p + counts[i]; k++)
        mask[(k % height) * width + Math.floor(k / height)] = 1;
    }
    p += counts[i];
  }
  return mask;
}

// A row-major 0/1 mask as run lengths from undrawn pixels (what POST /api/mask reads).
function maskRuns(mask) {
  const runs = [];
  let value = 0, n = 0;
  for (let i = 0; i < mask.length; i++) {
    if (mask[i] !== value) {
      runs.push(n);
      value = mask[i];
      n = 0;
    }
    n++;
  }
  runs.push(n);
  return runs;
}

// Drawing a mask on a view `v` (GET .../view or .../crop): a brush that adds or erases and a
// polygon that adds or erases (click its corners; Enter, a double click or a click on the first
// corner closes it; Escape drops it). `initial`: the mask to start from (row-major) or null;
// `context`: other objects' masks to show faintly; save(mask) posts it. The mask is what the
// person says the object covers in this view; the server casts it onto the mesh.
function maskEditor(v, initial, colour, context, save, saveLabel) {
  const w = v.width, h = v.height;
  let mask = initial ? initial.slice() : new Uint8Array(w * h);
  const canvas = el('canvas', {id: 'draw', class: 'draw', width: w, height: h});
  const ctx = canvas.getContext('2d', {willReadFrequently: true});
  let base = null, tool = 'brush', erase = false, radius = 8, poly = [], down = false;
  const status = el('span', {class: 'muted'});
  const redraw = () => {
    if (!base) return;
    const frame = new ImageData(new Uint8ClampedArray(base.data), w, h);
    for (let p = 0; p < mask.length; p++) {
      if (!mask[p]) continue;
      const o = 4 * p;
      for (let c = 0; c < 3; c++) frame.data[o + c] = 0.45 * frame.data[o + c] + 0.55 * colour[c];
    }
    // The mask's edge in white, so that the border being judged is crisp.
    for (let y = 0; y < h; y++) {
      for (let x = 0; x < w; x++) {
        const p = y * w + x;
        if (mask[p] &&
            (x === 0 || y === 0 || x === w - 1 || y === h - 1 || !mask[p - 1] || !mask[p + 1] ||
             !mask[p - w] || !mask[p + w])) {
          frame.data.set([255, 255, 255], 4 * p);
        }
      }
    }
    ctx.putImageData(frame, 0, 0);
    if (poly.length) {
      ctx.strokeStyle = erase ? '#ff1744' : '#00e5ff';
      ctx.lineWidth = 2;
      ctx.beginPath();
      poly.forEach(([x, y], i) => i ? ctx.lineTo(x, y) : ctx.moveTo(x, y));
      ctx.stroke();
      poly.forEach(([x, y]) => ctx.fillRect(x - 2, y - 2, 4, 4));
    }
    const n = mask.reduce((a, b) => a + b, 0);
    status.textContent = `${n} pixels drawn`;
    canvas.dataset.pixels = n;
  };
  const img = new Image();
  img.onload = () => {
    ctx.drawImage(img, 0, 0);
    const frame = ctx.getImageData(0, 0, w, h);
    const at = context.map(o => paintCounts(frame.data, w, h, o.visible, o.colour, 0.25));
    ctx.putImageData(frame, 0, 0);
    context.forEach((o, k) => at[k] && labelAt(ctx, o.class, at[k][0], at[k][1]));
    base = ctx.getImageData(0, 0, w, h);
    redraw();
  };
  img.src = v.image;
  const pixel = ev => {
    const r = canvas.getBoundingClientRect();
    return [(ev.clientX - r.left) * w / r.width, (ev.clientY - r.top) * h / r.height];
  };
  const stamp = ([cx, cy]) => {
    for (let y = Math.max(0, Math.floor(cy - radius)); y <= Math.min(h - 1, cy + radius); y++) {
      for (let x = Math.max(0, Math.floor(cx - radius)); x <= Math.min(w - 1, cx + radius); x++) {
        if ((x + 0.5 - cx) ** 2 + (y + 0.5 - cy) ** 2 <= radius * radius)
          mask[y * w + x] = erase ? 0 : 1;
      }
    }
    redraw();
  };
  const closePolygon = () => {
    if (poly.length >= 3) {
      const off = document.createElement('canvas');
      off.width = w, off.height = h;
      const o = off.getContext('2d', {willReadFrequently: true});
      o.beginPath();
      poly.forEach(([x, y], i) => i ? o.lineTo(x, y) : o.moveTo(x, y));
      o.closePath();
      o.fill();
      const a = o.getImageData(0, 0, w, h).data;
      for (let p = 0; p < mask.length; p++)
        if (a[4 * p + 3] >= 128) mask[p] = erase ? 0 : 1;
    }
    poly = [];
    redraw();
  };
  canvas.addEventListener('mousedown', ev => {
    ev.preventDefault();
    canvas.focus();
    const at = pixel(ev);
    if (tool === 'brush') {
      down = true;
      stamp(at);
      return;
    }
    if (poly.length >= 3 && Math.hypot(at[0] - poly[0][0], at[1] - poly[0][1]) < 6) {
      closePolygon();
      return;
    }
    poly.push(at);
    redraw();
  });
  canvas.addEventListener('mousemove', ev => {
    if (down && tool === 'brush') stamp(pixel(ev));
  });
  window.addEventListener('mouseup', () => {
    down = false;
  });
  canvas.addEventListener('dblclick', ev => {
    ev.preventDefault();
    if (tool === 'polygon') closePolygon();
  });
  canvas.tabIndex = 0;
  canvas.addEventListener('keydown', ev => {
    if (ev.key === 'Enter')
      closePolygon();
    else if (ev.key === 'Escape') {
      poly = [];
      redraw();
    }
    ev.stopPropagation();  // the review queue's keys are not the editor's
  });
  const tools = el('span', {});
  const choose = (t, e) => () => {
    tool = t, erase = e, poly = [];
    for (const b of tools.children)
      b.classList.toggle('on', b.dataset.tool === `${t}${e ? '-' : '+'}`);
    redraw();
  };
  const toolButton = (t, e, text) =>
      el('button', {
        id: `tool-${t}${e ? '-erase' : ''}`,
        'data-tool': `${t}${e ? '-' : '+'}`,
        onclick: choose(t, e)
      },
         text);
  tools.append(
      toolButton('brush', false, 'brush +'), toolButton('brush', true, 'brush −'),
      toolButton('polygon', false, 'polygon +'), toolButton('polygon', true, 'polygon −'));
  const size = el('input', {
    type: 'number',
    id: 'brush-size',
    value: radius,
    min: 1,
    max: 80,
    onchange: () => {
      radius = Math.max(1, Math.min(80, Number(size.value) || 8));
    }
  });
  choose('brush', false)();
  const saveButton =
      el('button', {
        id: 'mask-save',
        onclick: async () => {
          try {
            status.textContent = 'casting onto the mesh…';
            await save(mask);
          } catch (e) {
            status.textContent = e.message;
            status.className = 'error';
          }
        }
      },
         saveLabel || 'save mask');
  canvas.maskEditor = {
    mask: () => mask,
    set: m => {
      mask = m;
      redraw();
    }
  };
  return el(
      'div', {class: 'editor'},
      el('div', {class: 'toolbar'}, tools, el('label', {}, ' radius ', size),
         el('button', {
           id: 'mask-reset',
           onclick: () => {
             mask = initial ? initial.slice() : new Uint8Array(w * h);
             redraw();
           }
         },
            'reset'),
         el('button', {
           id: 'mask-clear',
           onclick: () => {
             mask = new Uint8Array(w * h);
             redraw();
           }
         },
            'clear'),
         saveButton, status),
      canvas,
      el('div', {class: 'muted'},
         'brush: drag · polygon: click the corners, then Enter, a double ' +
             'click or the first corner · Escape drops a polygon'));
}

// The view part of a POST /api/mask body: the camera and the view the mask was drawn on.
const viewOf = v => v.tile ?
    {camera: v.camera, tile: v.tile} :
    {camera: v.camera, yaw: v.yaw, pitch: v.pitch, fov: v.fov, size: v.size};

// The paper's verification view of an object: centred on it, its whole box and 20 % more in
// frame, from the panorama whose final instance of it is largest, its visible mask drawn and
// its class named (GET /api/objects/ID/crop). With --edit, "correct the mask" draws on it.
function cropView(id) {
  const canvas = el('canvas', {id: 'crop', width: 320, height: 320});
  const note = el('div', {class: 'muted'});
  const box = el('div', {}, el('h2', {}, 'Verification view'), canvas, note);
  const correct = () => api(`objects/${id}/crop?size=480`).then(v => {
    const me = v.objects.find(o => o.id === id);
    const initial = me ? countsToMask(me.visible, v.width, v.height) : null;
    const others = v.objects.filter(o => o.id !== id);
    box.replaceChildren(
        el('h2', {}, 'Correct the mask'),
        maskEditor(v, initial, me ? me.colour : [255, 160, 0], others, async mask => {
          await post('mask', {object: id, ...viewOf(v), runs: maskRuns(mask)});
          await refreshOverview();
          route();
        }));
  });
  api(`objects/${id}/crop?size=320`).then(v => {
    const img = new Image();
    img.onload = () => {
      const ctx = canvas.getContext('2d', {willReadFrequently: true});
      ctx.drawImage(img, 0, 0);
      const frame = ctx.getImageData(0, 0, v.width, v.height);
      const me = v.objects.find(o => o.id === id);
      const at = me ? paintCounts(frame.data, v.width, v.height, me.visible, me.colour, 0.45) : null;
      ctx.putImageData(frame, 0, 0);
      if (at) labelAt(ctx, me.class, at[0], at[1]);
      note.replaceChildren(link('#/camera/' + v.camera, 'camera #' + v.camera),
        ` · yaw ${v.yaw.toFixed(0)}° pitch ${v.pitch.toFixed(0)}° fov ${v.fov.toFixed(0)}°` +
        (me ? ` · ${me.visible_pixels} visible pixels` : ' · not visible from there'));
      if (overview.edit) {
        note.append(
            ' ',
            el('button', {
              id: 'correct-mask',
              onclick: () => correct().catch(
                  e => note.replaceChildren(el('span', {class: 'error'}, e.message)))
            },
               'correct the mask…'));
      }
      document.body.dataset.crop = `object ${id} camera ${v.camera}`;
    };
    img.src = v.image;
  }).catch(e => note.replaceChildren(el('span', {class: 'error'}, e.message)));
  return box;
}

// Adding missing objects (#/missing/CAMERA/K): the paper's five rectilinear views of a
// panorama, 72° of yaw apart (90° wide, so neighbours overlap by 18°), each with every accepted
// object's mask drawn and labelled (the others faint); the person says what is missing, per
// category, by drawing it with its class: a new object (source 'manual'), cast onto the mesh.
const kMissingViews = 5;
async function viewMissing(camera, k) {
  const [cam, rows] = await Promise.all([api('cameras/' + camera), api('objects')]);
  const c = cam.camera;
  if (c.projection !== 'equirectangular') {
    return [
      el('h1', {}, `Missing objects: camera ${c.name}`),
      el('p', {}, 'A posed image is its own view: draw on it from an object\'s page.')
    ];
  }
  const review = new Map(rows.map(r => [r.id, r.review]));
  const yaw = 360 * k / kMissingViews;
  const v = await api(`cameras/${camera}/view?yaw=${yaw}&pitch=0&fov=90&size=480`);
  const shown = v.objects.filter(o => review.get(o.id) !== 'rejected');
  const accepted = shown.filter(o => review.get(o.id) === 'accepted');
  const canvas = el('canvas', {id: 'missing', width: v.width, height: v.height});
  const img = new Image();
  img.onload = () => {
    const ctx = canvas.getContext('2d', {willReadFrequently: true});
    ctx.drawImage(img, 0, 0);
    const frame = ctx.getImageData(0, 0, v.width, v.height);
    const at = shown.map(
        o => paintCounts(
            frame.data, v.width, v.height, o.visible, o.colour,
            review.get(o.id) === 'accepted' ? 0.45 : 0.15));
    ctx.putImageData(frame, 0, 0);
    shown.forEach(
        (o, i) =>
            at[i] && review.get(o.id) === 'accepted' && labelAt(ctx, o.class, at[i][0], at[i][1]));
    document.body.dataset.missing = `camera ${camera} view ${k}`;
  };
  img.src = v.image;
  const counts = {};
  for (const o of accepted) counts[o.class] = (counts[o.class] || 0) + 1;
  const nav = [];
  for (let i = 0; i < kMissingViews; i++) {
    nav.push(
        el('button', {
          class: i === k ? 'on' : null,
          onclick: () => {
            location.hash = `#/missing/${camera}/${i}`;
          }
        },
           `${360 * i / kMissingViews}°`));
  }
  const area = el('div', {}, canvas);
  const cls =
      el('select', {id: 'missing-class'}, vocabulary.classes.map(n => el('option', {value: n}, n)));
  const draw =
      el('button', {
        id: 'missing-draw',
        onclick: () => {
          area.replaceChildren(
              el('h2', {}, `Draw the missing ${cls.value}`),
              maskEditor(v, null, [255, 160, 0], shown, async mask => {
                const j = await post(
                    'mask', {object: null, class: cls.value, ...viewOf(v), runs: maskRuns(mask)});
                await refreshOverview();
                location.hash = '#/object/' + j.object;
              }, 'add this object'));
        }
      },
         'draw it…');
  return [
    el('h1', {}, `Missing objects: camera ${c.name} (#${c.id}), view ${k + 1} of ${kMissingViews}`),
    el('div', {class: 'toolbar'}, nav,
       k + 1 < kMissingViews ? el('button', {
         id: 'missing-next',
         onclick: () => {
           location.hash = `#/missing/${camera}/${k + 1}`;
         }
       },
                                  'next view') :
                               null),
    el('p', {class: 'muted'},
       `${accepted.length} accepted objects in this view (labelled), ` +
           `${
               shown.length -
               accepted.length} not yet reviewed (faint). Is any instance of a category missing?`),
    area, el('h2', {}, 'Accepted here, by category'),
    table(Object.entries(counts).map(([k2, n]) => ({class: k2, objects: n})), ['class', 'objects']),
    overview.edit ? el('div', {class: 'toolbar'}, el('label', {}, 'missing: '), cls, draw) :
                    el('p', {class: 'muted'}, 'read-only: serve with --edit to add objects')
  ];
}

async function viewObject(id) {
  const j = await api('objects/' + id);
  const o = j.object;
  const review = o.review ? el('span', {class: o.review}, o.review) : el('span', {class: 'muted'}, 'not reviewed');
  const verdict = v => el('button', {id: 'review-' + v, onclick: async () => {
    await post('edit', {node_type: 'object', id, key: 'review', value: v});
    await refreshOverview();
    route();
  }}, v === 'accepted' ? 'accept' : v === 'rejected' ? 'reject' : 'undecide');
  return [
    el('h1', {}, `${o.class} #${o.id} `, review),
    overview.edit ? el('div', {class: 'toolbar'}, verdict('accepted'), verdict('rejected'),
                       verdict('unreviewed')) : null,
    el('div', {class: 'cols'},
      el('div', {}, el('h2', {}, 'Attributes'), facts(o)),
      el('div', {}, cropView(id),
        overview.edit ? [el('h2', {}, 'Correct'),
          editor('object', id, 'class', o.class, vocabulary.classes),
          editor('object', id, 'material', o.material, vocabulary.materials),
          editor('object', id, 'visual_texture', o.visual_texture, vocabulary.visual_textures),
          editor('object', id, 'tactile_texture', o.tactile_texture, vocabulary.tactile_textures),
          merger('object', id, j.nearby, n => `#${n.id} ${n.class}` +
                 (n.distance === null ? '' : ` (${n.distance} m away)`)),
          el('div', {}, link('#/3d/split/' + id, 'split off faces in 3D…'))] : null,
        el('h2', {}, 'Parent room'),
        j.room ? link('#/room/' + j.room.id, `${j.room.name || 'room ' + j.room.id}: ${j.room.scene_category || '?'}`) : '—',
        el('h2', {}, 'Affordances'), j.affordances.join(', ') || '—',
        el('h2', {}, 'Seen by (final instances)'),
        table(j.cameras, ['camera', 'name', 'area'],
              (r, c) => c === 'camera' ? link('#/camera/' + r.camera, '#' + r.camera) : undefined),
        el('h2', {}, 'User attributes'), table(j.attributes, ['key', 'value', 'source']),
        el('h2', {}, 'Changes'), changes(j.changes, 'object'))),
    el('h2', {}, 'Relationships (stored)'),
    table(j.relations, ['other', 'class', 'same_room', 'magnitude', 'volume_ratio', 'surface_distance'],
          (r, c) => c === 'other' ? link('#/object/' + r.other, '#' + r.other) : undefined),
  ];
}

async function viewRoom(id) {
  const j = await api('rooms/' + id);
  const r = j.room;
  return [
    el('h1', {}, `${r.name || 'room ' + r.id}: ${r.scene_category || '?'}`),
    el('div', {class: 'cols'},
      el('div', {}, el('h2', {}, 'Attributes'), facts(r)),
      el('div', {},
        overview.edit ? [el('h2', {}, 'Correct'),
          editor('room', id, 'scene_category', r.scene_category, vocabulary.scene_categories),
          editor('room', id, 'name', r.name, null),
          merger('room', id, j.nearby, n => `#${n.id} ${n.name || 'room'}: ${n.scene_category || '?'}` +
                 (n.distance === null ? '' : ` (${n.distance} m away)`))] : null,
        el('h2', {}, 'Objects'),
        table(j.objects, ['id', 'class', 'score', 'review'],
              (o, c) => c === 'id' ? link('#/object/' + o.id, '#' + o.id) : undefined),
        el('h2', {}, 'Cameras'),
        table(j.cameras, ['id', 'name'], (o, c) => c === 'id' ? link('#/camera/' + o.id, '#' + o.id) : undefined),
        el('h2', {}, 'Other rooms'),
        table(j.rooms, ['other', 'name', 'scene_category', 'relation', 'volume_ratio'],
              (o, c) => c === 'other' ? link('#/room/' + o.other, '#' + o.other) : undefined),
        el('h2', {}, 'Changes'), changes(j.changes, 'room'))),
  ];
}

// The review queue (#/review, #/review/ID): object after object, the first not yet reviewed
// (or ID), its verification view and class; keys a accept, r reject, n or → next, and the
// class list to relabel. Progress: how many are reviewed, of how many.
let reviewKeys = null;
async function viewReview(start) {
  const rows = await api('objects');
  const left = rows.filter(r => !r.review);
  const o = start ? rows.find(r => r.id === start) : left[0];
  const done = rows.length - left.length;
  document.body.dataset.review = `${done}/${rows.length}`;
  const head = el('h1', {}, `Review: ${done} of ${rows.length} objects reviewed`);
  if (reviewKeys) window.removeEventListener('keydown', reviewKeys);
  reviewKeys = null;
  if (!o) {
    const cams = (await api('cameras')).filter(c => c.projection === 'equirectangular');
    return [
      head,
      el('p', {}, 'Every object has a verdict. Next, what the pipeline missed: ',
         cams.map((c, i) => [i ? ', ' : '', link(`#/missing/${c.id}/0`, c.name)]))
    ];
  }
  const next = () => {
    const after = left.find(r => r.id > o.id) || left.find(r => r.id !== o.id);
    location.hash = after ? '#/review/' + after.id : '#/review';
  };
  const verdict = async v => {
    await post('edit', {node_type: 'object', id: o.id, key: 'review', value: v});
    await refreshOverview();
    const after = left.find(r => r.id > o.id) || left.find(r => r.id !== o.id);
    const target = after ? '#/review/' + after.id : '#/review';
    if (location.hash === target) route(); else location.hash = target;
  };
  if (overview.edit) {
    reviewKeys = ev => {
      if (!location.hash.startsWith('#/review') || ev.target.tagName === 'SELECT') return;
      if (ev.key === 'a') verdict('accepted');
      else if (ev.key === 'r') verdict('rejected');
      else if (ev.key === 'n' || ev.key === 'ArrowRight') next();
    };
    window.addEventListener('keydown', reviewKeys);
  }
  const button = (id, text, onclick) => el('button', {id, onclick}, text);
  return [head,
    el('p', {class: 'muted'}, `${left.length} left · ` +
       (overview.edit ? 'keys: a accept · r reject · n next' : 'read-only: serve with --edit to review')),
    el('h2', {}, link('#/object/' + o.id, `${o.class} #${o.id}`), ' ',
       el('span', {class: o.review || 'muted'}, o.review || 'not reviewed')),
    cropView(o.id),
    overview.edit ? el('div', {class: 'toolbar'},
      button('review-accept', 'accept (a)', () => verdict('accepted')),
      button('review-reject', 'reject (r)', () => verdict('rejected')),
      button('review-next', 'next (n)', next),
      editor('object', o.id, 'class', o.class, vocabulary.classes)) : null];
}

async function viewList(kind) {
  const rows = await api(kind);
  const columns = {objects: ['id', 'class', 'score', 'room', 'scene_category', 'views', 'review'],
                   rooms: ['id', 'name', 'scene_category', 'scene_category_source', 'floor_area', 'floor', 'objects'],
                   cameras: ['id', 'name', 'projection', 'width', 'height', 'room']}[kind];
  const one = {objects: 'object', rooms: 'room', cameras: 'camera'}[kind];
  return [el('h1', {}, kind), table(rows, columns,
    (r, c) => c === 'id' ? link(`#/${one}/${r.id}`, '#' + r.id) : undefined)];
}

async function viewChanges() {
  const rows = await api('changes');
  return [el('h1', {}, 'Manual changes'), changes(rows, null)];
}

// The mesh in 3D (three.js, cached by scripts/fetch-web): coloured by object, by room or by its
// own vertex colours; cut above a height to see inside; drag to orbit, wheel to zoom, click a
// face to open its object.
// The mesh in 3D, coloured by object, room or vertex colour; mode 'split' shows object `split`
// in orange among grey, its selected faces in blue, and splits them off into a new object.
async function view3d(mode, cut, split) {
  const THREE = await import('/vendor/three.module.js');
  const r = await fetch('/api/mesh');
  if (!r.ok) throw new Error((await r.json()).error);
  const buf = await r.arrayBuffer();
  const head = new Uint32Array(buf, 4, 3);
  const V = head[0], F = head[1];
  let off = 16;
  const pos = new Float32Array(buf, off, 3 * V); off += 12 * V;
  const faces = new Uint32Array(buf, off, 3 * F); off += 12 * F;
  const obj = new Int32Array(buf, off, F); off += 4 * F;
  const room = new Int32Array(buf, off, F); off += 4 * F;
  const col = head[2] ? new Uint8Array(buf, off, 3 * V) : null;
  let zmin = Infinity, zmax = -Infinity;
  for (let i = 2; i < pos.length; i += 3) { zmin = Math.min(zmin, pos[i]); zmax = Math.max(zmax, pos[i]); }
  if (cut === undefined) cut = Math.min(zmax, zmin + 2.0);
  const keep = [];
  for (let f = 0; f < F; f++) {
    const z = (pos[3 * faces[3 * f] + 2] + pos[3 * faces[3 * f + 1] + 2] + pos[3 * faces[3 * f + 2] + 2]) / 3;
    if (z <= cut) keep.push(f);
  }
  // One colour per object or room, made once; then plain loops over typed arrays. Rooms get a
  // proper colouring: two rooms whose boxes (of their faces, grown by 0.3 m) meet never share a
  // colour, the colours picked greedily by room id from a palette of well-apart hues.
  const roomColour = new Map();
  if (mode === 'room') {
    const box = new Map();
    for (let f = 0; f < F; f++) {
      if (room[f] < 0) continue;
      let b = box.get(room[f]);
      if (!b) box.set(room[f], b = [Infinity, Infinity, Infinity, -Infinity, -Infinity, -Infinity]);
      for (let k = 0; k < 3; k++) {
        const v = 3 * faces[3 * f + k];
        for (let a = 0; a < 3; a++) {
          b[a] = Math.min(b[a], pos[v + a]);
          b[a + 3] = Math.max(b[a + 3], pos[v + a]);
        }
      }
    }
    const ids = [...box.keys()].sort((a, b) => a - b), g = 0.3;
    const meet = (p, q) => [0, 1, 2].every(a => p[a] - g <= q[a + 3] && q[a] - g <= p[a + 3]);
    for (const id of ids) {
      const used = new Set(ids.filter(o => roomColour.has(o) && meet(box.get(id), box.get(o)))
                              .map(o => roomColour.get(o)));
      let k = 0;
      while (used.has(k)) k++;
      roomColour.set(id, k);
    }
    document.body.dataset.roomColours = JSON.stringify(Object.fromEntries(roomColour));
  }
  const grey = [200 / 255, 200 / 255, 200 / 255], palette = new Map();
  const colourOf = id => {
    if (id < 0) return grey;
    let rgb = palette.get(id);
    if (!rgb) {
      rgb = mode === 'room' ? hue(roomColour.get(id) ?? id).map(x => (0.5 * x + 110) / 255)
                            : hue(id).map(x => x / 255);
      palette.set(id, rgb);
    }
    return rgb;
  };
  const selected = new Set();  // split mode: faces to split off
  const orange = [1, 0.6, 0.2], blue = [0.1, 0.4, 0.95], pale = [0.86, 0.86, 0.86];
  const faceRgb = f => mode === 'split' ? (obj[f] !== split ? pale : selected.has(f) ? blue : orange)
    : mode === 'object' ? colourOf(obj[f]) : mode === 'room' ? colourOf(room[f]) : null;
  const n = keep.length, p = new Float32Array(9 * n), c = new Float32Array(9 * n);
  const paint = k => {
    const rgb = faceRgb(keep[k]);
    for (let j = 0; j < 9; j++) c[9 * k + j] = rgb[j % 3];
  };
  for (let k = 0; k < n; k++) {
    const f = keep[k];
    const rgb = faceRgb(f);
    for (let j = 0; j < 3; j++) {
      const v = faces[3 * f + j], o = 9 * k + 3 * j;
      p[o] = pos[3 * v]; p[o + 1] = pos[3 * v + 1]; p[o + 2] = pos[3 * v + 2];
      if (rgb) {
        c[o] = rgb[0]; c[o + 1] = rgb[1]; c[o + 2] = rgb[2];
      } else if (col) {
        c[o] = col[3 * v] / 255; c[o + 1] = col[3 * v + 1] / 255; c[o + 2] = col[3 * v + 2] / 255;
      } else {
        c[o] = c[o + 1] = c[o + 2] = grey[0];
      }
    }
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(p, 3));
  geometry.setAttribute('color', new THREE.BufferAttribute(c, 3));
  geometry.computeVertexNormals();
  geometry.computeBoundingSphere();
  const mesh = new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({vertexColors: true, side: THREE.DoubleSide}));
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f4f4);
  scene.add(mesh, new THREE.AmbientLight(0xffffff, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(0.4, -0.6, 1);
  scene.add(sun);
  // Inside the window: no taller than what the bar, the title and the toolbar above it leave.
  const width = Math.min(1400, main.clientWidth - 20);
  const height = Math.max(240, Math.min(Math.round(width * 0.6), window.innerHeight - 150));
  const renderer = new THREE.WebGLRenderer({antialias: true});
  renderer.setSize(width, height);
  renderer.domElement.id = 'mesh3d';
  const camera = new THREE.PerspectiveCamera(50, width / height, 0.05, 500);
  camera.up.set(0, 0, 1);
  let target = geometry.boundingSphere.center.clone();
  let azimuth = -0.9, elevation = 0.9, distance = 2.2 * geometry.boundingSphere.radius;
  const mine = [];  // split mode: the indices (into keep) of the object's faces, and its centre
  if (mode === 'split') {
    for (let k = 0; k < n; k++) if (obj[keep[k]] === split) mine.push(k);
    if (mine.length) {
      const box = new THREE.Box3();
      for (const k of mine) for (let j = 0; j < 3; j++) box.expandByPoint(new THREE.Vector3(p[9 * k + 3 * j], p[9 * k + 3 * j + 1], p[9 * k + 3 * j + 2]));
      target = box.getCenter(new THREE.Vector3());
      distance = Math.max(1, 2.5 * box.getSize(new THREE.Vector3()).length());
    }
  }
  const render = () => {
    camera.position.set(target.x + distance * Math.cos(elevation) * Math.cos(azimuth),
                        target.y + distance * Math.cos(elevation) * Math.sin(azimuth),
                        target.z + distance * Math.sin(elevation));
    camera.lookAt(target);
    renderer.render(scene, camera);
  };
  let drag = null, moved = false, box = null;
  const canvas = renderer.domElement;
  const frame = el('div', {class: 'frame3d'}, canvas);
  const band = el('div', {class: 'band'});
  // Split mode: faces of the object whose centre falls inside a shift-dragged rectangle are
  // selected (alt: deselected); a face's centre is the mean of its corners.
  const centre = k => new THREE.Vector3((p[9 * k] + p[9 * k + 3] + p[9 * k + 6]) / 3,
    (p[9 * k + 1] + p[9 * k + 4] + p[9 * k + 7]) / 3, (p[9 * k + 2] + p[9 * k + 5] + p[9 * k + 8]) / 3);
  const count = el('span', {id: 'split-count'});
  const select = (test, on) => {
    for (const k of mine) {
      if (!test(k)) continue;
      if (on) selected.add(keep[k]); else selected.delete(keep[k]);
      paint(k);
    }
    geometry.attributes.color.needsUpdate = true;
    count.textContent = `${selected.size} of ${mine.length} faces selected`;
    render();
  };
  canvas.addEventListener('mousedown', ev => {
    if (mode === 'split' && (ev.shiftKey || ev.altKey)) {
      const r = canvas.getBoundingClientRect();
      box = {x: ev.clientX - r.left, y: ev.clientY - r.top, on: !ev.altKey};
      frame.append(band);
      return;
    }
    drag = [ev.clientX, ev.clientY, azimuth, elevation]; moved = false;
  });
  window.addEventListener('mouseup', ev => {
    drag = null;
    if (!box) return;
    const r = canvas.getBoundingClientRect();
    const x0 = Math.min(box.x, ev.clientX - r.left), x1 = Math.max(box.x, ev.clientX - r.left);
    const y0 = Math.min(box.y, ev.clientY - r.top), y1 = Math.max(box.y, ev.clientY - r.top);
    const on = box.on;
    box = null; moved = true;
    band.remove();
    select(k => {
      const q = centre(k).project(camera);
      const x = (q.x + 1) / 2 * r.width, y = (1 - q.y) / 2 * r.height;
      return q.z < 1 && x >= x0 && x <= x1 && y >= y0 && y <= y1;
    }, on);
  });
  canvas.addEventListener('mousemove', ev => {
    if (box) {
      const r = canvas.getBoundingClientRect(), x = ev.clientX - r.left, y = ev.clientY - r.top;
      Object.assign(band.style, {left: Math.min(x, box.x) + 'px', top: Math.min(y, box.y) + 'px',
        width: Math.abs(x - box.x) + 'px', height: Math.abs(y - box.y) + 'px'});
      return;
    }
    if (!drag) return;
    moved = moved || Math.abs(ev.clientX - drag[0]) + Math.abs(ev.clientY - drag[1]) > 3;
    azimuth = drag[2] - (ev.clientX - drag[0]) * 0.01;
    elevation = Math.max(-1.5, Math.min(1.5, drag[3] + (ev.clientY - drag[1]) * 0.01));
    render();
  });
  canvas.addEventListener('wheel', ev => {
    ev.preventDefault();
    distance *= ev.deltaY > 0 ? 1.1 : 1 / 1.1;
    render();
  }, {passive: false});
  canvas.addEventListener('click', ev => {
    if (moved || mode === 'split') return;
    const rect = canvas.getBoundingClientRect();
    const ray = new THREE.Raycaster();
    ray.setFromCamera(new THREE.Vector2((ev.clientX - rect.left) / rect.width * 2 - 1,
                                        -(ev.clientY - rect.top) / rect.height * 2 + 1), camera);
    const hit = ray.intersectObject(mesh)[0];
    if (hit && obj[keep[hit.faceIndex]] >= 0) location.hash = '#/object/' + obj[keep[hit.faceIndex]];
  });
  render();
  const modes = ['object', 'room', 'colour'].map(m => el('button', {class: m === mode ? 'on' : null,
    onclick: () => { location.hash = `#/3d/${m}/${cut.toFixed(2)}`; }}, 'by ' + m));
  const cutInput = el('input', {type: 'number', id: 'cut', step: 0.1, value: cut.toFixed(2)});
  document.body.dataset.view3d = `${keep.length} faces, ${Math.round(performance.now())} ms`;
  if (mode === 'split') {
    const o = (await api('objects/' + split)).object;
    const z = el('input', {type: 'number', id: 'split-z', step: 0.05, value: (o.location_z ?? 0).toFixed(2)});
    const cls = el('select', {id: 'split-class'}, vocabulary.classes.map(v =>
      el('option', {value: v, selected: v === o.class ? 'selected' : null}, v)));
    const status = el('span', {class: 'muted'});
    const above = el('button', {id: 'split-above', onclick: () =>
      select(k => centre(k).z > Number(z.value), true)}, 'select above');
    const below = el('button', {id: 'split-below', onclick: () =>
      select(k => centre(k).z < Number(z.value), true)}, 'select below');
    const go = el('button', {id: 'split-go', onclick: async () => {
      // Runs of consecutive ids as [first, last]: a short body for large selections.
      const ids = [...selected].sort((a, b) => a - b), runs = [];
      for (const f of ids) {
        if (runs.length && runs[runs.length - 1][1] === f - 1) runs[runs.length - 1][1] = f;
        else runs.push([f, f]);
      }
      try {
        status.textContent = 'splitting…';
        const j = await post('split', {object: split, faces: runs, class: cls.value});
        await refreshOverview();
        location.hash = '#/object/' + j.object;
      } catch (e) { status.textContent = e.message; status.className = 'error'; }
    }}, 'split off as a new object');
    select(() => false, true);
    return [el('h1', {}, link('#/object/' + split, `${o.class} #${split}`), ': split off faces'),
            el('div', {class: 'toolbar'}, 'shift-drag: select · alt-drag: deselect · drag: orbit · wheel: zoom · ',
               el('label', {}, 'z '), z, above, below,
               el('button', {onclick: () => select(() => true, false)}, 'clear'), ' ', count),
            el('div', {class: 'toolbar'}, el('label', {}, 'new object\'s class '), cls, go, status),
            frame];
  }
  return [el('h1', {}, `3D: ${F} faces`),
          el('div', {class: 'toolbar'}, modes, el('label', {}, ' cut above z '), cutInput,
             el('button', {onclick: () => { location.hash = `#/3d/${mode}/${cutInput.value}`; }}, 'cut'),
             el('span', {class: 'muted'}, ' drag: orbit · wheel: zoom · click: open the object')),
          frame];
}

// ---- Routing --------------------------------------------------------------------------------

async function route() {
  const parts = location.hash.replace(/^#\/?/, '').split('/');
  let view;
  try {
    switch (parts[0]) {
      case '': view = await viewOverview(); break;
      case 'plan': view = await viewPlan(Number(parts[1] || 0)); break;
      case 'camera': view = await viewCamera(Number(parts[1])); break;
      case 'object': view = await viewObject(Number(parts[1])); break;
      case 'room': view = await viewRoom(Number(parts[1])); break;
      case 'objects': case 'rooms': case 'cameras': view = await viewList(parts[0]); break;
      case 'changes': view = await viewChanges(); break;
      case 'review': view = await viewReview(parts[1] ? Number(parts[1]) : undefined); break;
      case 'missing':
        view = await viewMissing(
            Number(parts[1]), Math.max(0, Math.min(kMissingViews - 1, Number(parts[2] || 0))));
        break;
      case '3d': view = parts[1] === 'split'
        ? await view3d('split', parts[3] ? Number(parts[3]) : undefined, Number(parts[2]))
        : await view3d(parts[1] || 'object', parts[2] ? Number(parts[2]) : undefined); break;
      default: view = [el('p', {class: 'error'}, 'no such page: ' + location.hash)];
    }
  } catch (e) {
    view = [el('p', {class: 'error'}, e.message)];
  }
  main.replaceChildren(...[view].flat().filter(x => x));
  document.body.dataset.ready = location.hash || '#/';
}

async function start() {
  await refreshOverview();
  vocabulary = await api('vocabulary');
  const nav = document.getElementById('nav');
  nav.append(link('#/plan/' + (overview.floors.length ? overview.floors[0].number : 0), 'plan'),
             link('#/rooms', 'rooms'), link('#/objects', 'objects'), link('#/cameras', 'cameras'),
             link('#/review', 'review'), link('#/changes', 'changes'), link('#/3d', '3D'));
  window.addEventListener('hashchange', route);
  await route();
}

start().catch(e => { main.textContent = e.message; });
