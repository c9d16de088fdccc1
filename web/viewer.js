// The 3D view on report.html: scene.glb with orbit / zoom / pan and a before/after toggle.
// Bundled with three.js into one classic script (web/CMakeLists.txt runs esbuild), because
// Chromium refuses ES modules and fetch() on file:// pages; the glb arrives the same way, as
// base64 in viewer/scene.glb.js (window.T2S_SCENE_GLB), and is parsed with GLTFLoader.parse.
//
// The page's status goes on the viewer element as data-state: "loading", "ok" once a frame with
// the scene is drawn, "no-webgl", "error"; the message is shown under the canvas. Once drawn it
// logs one line, "T2S-VIEWER ready look=after|before canvas=x,y,w,h dpr=D meshes=N", for a
// headless browser test (tests/test_e2e_stylize_viewer.c). report.html#before opens in the grey look.
// The glb's PBR maps (normalTexture, metallicRoughnessTexture) are GLTFLoader's: MeshStandardMaterial
// reads both. report.html#flat drops the normal maps (relief off), so a test can see what they add;
// the ready line then says normal_maps=0.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

function decodeBase64(text) {
  if (typeof Uint8Array.fromBase64 === 'function') return Uint8Array.fromBase64(text);
  const bin = atob(text);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return bytes;
}

function boxOf(objects) {
  const box = new THREE.Box3();
  for (const o of objects) box.expandByObject(o);
  return box;
}

// Start inside the room, above the furniture, looking at the furniture's centre from where the
// view is most open: candidate eyes near the corners and the middle of the walls, each scored by
// how far rays across its view frustum travel before they hit an object's bounding box (an eye
// inside or right behind a wardrobe scores low). Without structure, outside looking in.
function initialView(structure, objects, whole, fovDeg, aspect) {
  const room = structure.length ? boxOf(structure) : null;
  const furniture = objects.length ? boxOf(objects) : whole;
  const focus = furniture.getCenter(new THREE.Vector3());
  if (!room || room.isEmpty()) {
    const size = whole.getSize(new THREE.Vector3()).length();
    return { eye: focus.clone().add(new THREE.Vector3(0.6, 0.5, 0.8).multiplyScalar(size)), target: focus };
  }
  const lo = room.min, hi = room.max, size = room.getSize(new THREE.Vector3());
  focus.y = Math.min(focus.y, lo.y + 0.4 * size.y);
  const boxes = objects.map((o) => new THREE.Box3().setFromObject(o));
  const ray = new THREE.Ray(), hit = new THREE.Vector3(), inside = new THREE.Box3(lo.clone(), hi.clone());
  const cam = new THREE.PerspectiveCamera(fovDeg, aspect, 0.01, 100);
  let best = null;
  for (const [fx, fz] of [[0, 0], [1, 0], [0, 1], [1, 1], [0.5, 0], [0.5, 1], [0, 0.5], [1, 0.5]])
    for (const pull of [0.08, 0.16, 0.26])
      for (const h of [0.62, 0.78]) {
        const eye = new THREE.Vector3(lo.x + size.x * (pull + fx * (1 - 2 * pull)), lo.y + h * size.y,
                                      lo.z + size.z * (pull + fz * (1 - 2 * pull)));
        if (boxes.some((b) => b.containsPoint(eye))) continue;
        cam.position.copy(eye);
        cam.lookAt(focus);
        cam.updateMatrixWorld();
        let score = 0;
        for (let i = 0; i < 5; i++)
          for (let j = 0; j < 3; j++) {
            const ndc = new THREE.Vector3(-0.8 + 0.4 * i, -0.6 + 0.6 * j, 0.5).unproject(cam);
            ray.set(eye, ndc.sub(eye).normalize());
            let d = Infinity;
            for (const b of boxes) if (ray.intersectBox(b, hit)) d = Math.min(d, hit.distanceTo(eye));
            // rays that miss every object end on the room's walls, floor or ceiling
            const inv = ray.intersectBox(inside, hit) ? hit.distanceTo(eye) : 0;
            score += Math.min(d, inv, size.length());
          }
        score += 0.5 * eye.distanceTo(focus);
        if (!best || score > best.score) best = { eye, score };
      }
  return { eye: best ? best.eye : new THREE.Vector3(lo.x, hi.y, lo.z), target: focus };
}

// A primitive without a material gets glTF's default one, which is fully metallic and so
// nearly black without an environment; text2scene's vertex-coloured objects mean matte colour.
function usesDefaultMaterial(gltf, mesh) {
  const a = gltf.parser.associations.get(mesh);
  if (!a || a.meshes === undefined) return false;
  const prims = gltf.parser.json.meshes[a.meshes].primitives;
  const prim = prims[a.primitives === undefined ? 0 : a.primitives];
  return prim && prim.material === undefined;
}

function matte(material) {
  const m = material.clone();
  m.metalness = 0;
  m.roughness = 1;
  return m;
}

function greyMaterial(original) {
  // The "before" look: what the tool renders before stylization, every surface linear grey 0.5.
  return new THREE.MeshStandardMaterial({ color: new THREE.Color(0.5, 0.5, 0.5), roughness: 0.9, metalness: 0,
                                          side: original.side });
}

// The light's parts, as shares of the stills' shading (see start): walls face-on 0.35 + 0.5 * 0.91
// + 0.35 * (0.26-0.43) = 0.90-0.96 (the stills: 1.0 face-on, 0.86 on average); floors seen from
// eye height about 0.95 (0.8).
const AMBIENT = 0.35, HEADLIGHT = 0.5, TOP = 0.35;

function start(root) {
  const canvas = root.querySelector('canvas');
  const status = root.querySelector('.t2s-status');
  const toggle = root.querySelector('button');
  const say = (state, text) => {
    root.dataset.state = state;
    status.textContent = text;
  };
  if (!window.T2S_SCENE_GLB) return say('error', 'viewer/scene.glb.js did not load');

  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
  } catch (e) {
    return say('no-webgl', 'WebGL is not available in this browser; the still images below show the scene.');
  }
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  // Lit as the stills are (src/render/render.h: linear colour * (ambient 0.45 + 0.6 max(0, n.l)),
  // l fixed to the camera at (0.2, 0.4, 1), clamped, sRGB-encoded, no tone curve), with part of
  // the ambient moved into a light from above: a headlight alone shows no relief (the normal maps
  // changed 0.2 % of the pixels), and a room is lit from above. A Lambertian surface in three.js
  // reflects albedo / pi of a light's intensity, hence the pi. A sky-and-sun rig with a tone curve
  // lit the walls at about 0.3-0.5 of their albedo where the stills show 0.86, so a beige wall
  // looked dark brown beside the same wall in the stills.
  renderer.toneMapping = THREE.NoToneMapping;
  renderer.outputColorSpace = THREE.SRGBColorSpace; // the glb's colours are linear, its textures sRGB

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xeeeeee);
  const camera = new THREE.PerspectiveCamera(55, 1, 0.01, 100);
  // neutral lights: the grey look stays grey, the colours are the scene's own
  scene.add(new THREE.AmbientLight(0xffffff, AMBIENT * Math.PI));
  const headlight = new THREE.DirectionalLight(0xffffff, HEADLIGHT * Math.PI);
  headlight.position.set(0.2, 0.4, 1);
  headlight.target.position.set(0, 0, 0);
  camera.add(headlight, headlight.target); // moves with the view, as the stills' light does
  scene.add(camera);
  const top = new THREE.DirectionalLight(0xffffff, TOP * Math.PI);
  scene.add(top, top.target);
  const controls = new OrbitControls(camera, canvas);

  const draw = () => renderer.render(scene, camera);
  const fit = () => {
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (!w || !h) return;
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    draw();
  };
  controls.addEventListener('change', draw);
  window.addEventListener('resize', fit);

  const fail = (err) => {
    say('error', 'scene.glb: ' + (err && err.message ? err.message : err));
    console.error('text2scene viewer: scene.glb:', err);
  };
  const loader = new GLTFLoader();
  // Textures through <img> elements (TextureLoader) instead of fetch + createImageBitmap: an
  // image that is loading delays the page's load event, so the scene is drawn before "load"
  // and a headless --screenshot, which is taken after it, shows it.
  loader.register((parser) => {
    parser.textureLoader = new THREE.TextureLoader(parser.options.manager);
    return { name: 't2s_textures_as_images' };
  });
  let bytes;
  try {
    bytes = decodeBase64(window.T2S_SCENE_GLB);
  } catch (e) {
    return fail(e);
  }
  // parse throws for a header it cannot read and calls back for later problems
  try {
    loader.parse(bytes.buffer, '', (gltf) => onScene(gltf), fail);
  } catch (e) {
    fail(e);
  }

  function onScene(gltf) {
    const model = gltf.scene;
    scene.add(model);
    const structure = [], objects = [], meshes = [];
    const flat = window.location.hash.includes('flat');
    let normalMaps = 0;
    model.traverse((o) => {
      const x = o.userData || {};
      if (x.t2s_structure) structure.push(o);
      else if (x.t2s_class) objects.push(o);
      if (o.isMesh) {
        if (usesDefaultMaterial(gltf, o)) o.material = matte(o.material);
        if (o.material.normalMap && flat) {
          o.material = o.material.clone();
          o.material.normalMap = null;
        }
        if (o.material.normalMap) normalMaps++;
        meshes.push({ mesh: o, after: o.material, before: greyMaterial(o.material) });
      }
    });
    const whole = boxOf([model]);
    const diag = whole.getSize(new THREE.Vector3()).length() || 1;
    const view = initialView(structure, objects, whole, camera.fov, canvas.clientWidth / (canvas.clientHeight || 1));
    camera.position.copy(view.eye);
    camera.near = diag / 1000;
    camera.far = diag * 10;
    controls.target.copy(view.target);
    controls.maxDistance = diag * 3;
    const c = whole.getCenter(new THREE.Vector3());
    top.position.set(c.x + 0.3 * diag, whole.max.y + diag, c.z + 0.5 * diag);
    top.target.position.copy(c);
    controls.update();

    let showingAfter = true;
    const setLook = (after) => {
      showingAfter = after;
      for (const m of meshes) m.mesh.material = after ? m.after : m.before;
      toggle.textContent = after ? 'show before (grey)' : 'show after (stylized)';
      root.dataset.look = after ? 'after' : 'before';
    };
    toggle.disabled = false;
    toggle.addEventListener('click', () => { setLook(!showingAfter); draw(); });
    setLook(!window.location.hash.includes('before'));
    fit();
    say('ok', `${meshes.length} meshes · drag to orbit, wheel to zoom, right-drag to pan`);
    const r = canvas.getBoundingClientRect();
    console.log(`T2S-VIEWER ready look=${root.dataset.look} canvas=${Math.round(r.left + window.scrollX)},` +
                `${Math.round(r.top + window.scrollY)},${Math.round(r.width)},${Math.round(r.height)} ` +
                `dpr=${renderer.getPixelRatio()} meshes=${meshes.length} normal_maps=${normalMaps}`);
  }
}

window.addEventListener('DOMContentLoaded', () => {
  for (const root of document.querySelectorAll('[data-t2s-viewer]')) start(root);
});
