// The 3D view: a solid figure (cylinders for the bones, spheres for the joints) on a floor
// grid, the path, foot prints where supports began, an orbit camera that can follow.
// World frame of freewalk: metres, z up, walking along +x at the start.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { watchSize } from "./size.js";

const UP = new THREE.Vector3(0, 0, 1);
const Y = new THREE.Vector3(0, 1, 0);
const MAX_PRINTS = 48;

function side(name) {
  return name.startsWith("Left") ? "left" : name.startsWith("Right") ? "right" : "mid";
}

function boneRadius(name) {
  // Bones are named by their child joint: Spine = pelvis to lumbar, Chest = lumbar to chest,
  // Neck = the upper trunk, Head = the neck itself.
  const trunk = { Spine: 0.09, Chest: 0.095, Neck: 0.085, Head: 0.042 };
  if (name in trunk) return trunk[name];
  if (/UpLeg/.test(name)) return 0.062;
  if (/Leg$/.test(name)) return 0.05;
  if (/Foot|Toe|sole/.test(name)) return 0.032;
  if (/ForeArm|Hand/.test(name)) return 0.033;
  if (/Arm/.test(name)) return 0.042;
  if (/Shoulder/.test(name)) return 0.04;
  return 0.07;
}

function chopped(points, step) {
  // A polyline cut into pieces no longer than ``step`` metres. Some software rasterisers drop
  // a whole line segment that reaches behind the camera; short pieces lose only that piece.
  const out = [];
  for (let i = 0; i + 1 < points.length; i++) {
    const a = points[i];
    const b = points[i + 1];
    const n = Math.max(1, Math.ceil(a.distanceTo(b) / step));
    for (let k = 0; k < n; k++) out.push(a.clone().lerp(b, k / n));
  }
  if (points.length) out.push(points[points.length - 1].clone());
  return out;
}

function floorGrid(half, cell) {
  // Grid lines on the floor z = 0 (x-y plane), every ``cell`` metres, each cut into cells.
  const minor = [];
  const major = [];
  for (let i = -half; i <= half; i += cell) {
    const list = Math.abs(i % 5) < 1e-9 ? major : minor;
    for (let j = -half; j < half; j += cell) {
      list.push(i, j, 0, i, j + cell, 0, j, i, 0, j + cell, i, 0);
    }
  }
  const group = new THREE.Group();
  for (const [arr, color] of [[minor, 0x5d6772], [major, 0x7d8995]]) {
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.Float32BufferAttribute(arr, 3));
    group.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color })));
  }
  return group;
}

function isSoftwareGL() {
  try {
    const gl = document.createElement("canvas").getContext("webgl");
    if (!gl) return true;
    const ext = gl.getExtension("WEBGL_debug_renderer_info");
    const name = ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : "";
    const lose = gl.getExtension("WEBGL_lose_context");
    if (lose) lose.loseContext();
    return /SwiftShader|llvmpipe|softpipe|Software/i.test(name);
  } catch (e) {
    return true;
  }
}

export class WalkerView {
  constructor(canvas, meta) {
    this.canvas = canvas;
    this.meta = meta;
    // A software renderer (SwiftShader, llvmpipe: no GPU) cannot afford multisampling at the
    // display rate; ?aa=0 or ?aa=1 in the page's URL overrides the choice.
    this.software = isSoftwareGL();
    const query = new URLSearchParams(location.search);
    const aa = query.get("aa");
    const antialias = aa === null ? !this.software : aa === "1";
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias, powerPreference: "high-performance" });
    // Dynamic resolution: the render scale drops (down to half the CSS pixels) when the frame
    // rate falls below the display rate and comes back when there is time to spare;
    // ?scale=S in the URL fixes it.
    this.maxScale = this.software ? 1 : Math.min(window.devicePixelRatio || 1, 2);
    this.fixedScale = query.get("scale") !== null;
    if (this.fixedScale) this.maxScale = Math.min(Math.max(parseFloat(query.get("scale")) || 1, 0.25), 3);
    this.scale = this.maxScale;
    this.renderer.setPixelRatio(this.scale);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x2b3138);
    if (!this.software) this.scene.fog = new THREE.Fog(0x2b3138, 25, 70);

    this.camera = new THREE.PerspectiveCamera(40, 1, 0.05, 300);
    this.camera.up.copy(UP);
    this.camera.position.set(2.2, -4.2, 1.7);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(0, 0, 0.9);
    this.controls.enableDamping = false;
    this.controls.maxPolarAngle = Math.PI * 0.495;
    this.controls.update();
    this.follow = true;
    this.lastFollow = null;

    this.scene.add(new THREE.HemisphereLight(0xdfe8f5, 0x3a3228, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(3, -4, 8);
    this.scene.add(sun);

    this.buildFloor();
    this.buildFigure();
    this.pathGroup = new THREE.Group();
    this.scene.add(this.pathGroup);
    this.prints = [];
    this.printGroup = new THREE.Group();
    this.scene.add(this.printGroup);
    this.lastSupport = { left: null, right: null };
    this.printRev = null;
    this.printCount = 0;

    this.raycaster = new THREE.Raycaster();
    this.floorPlane = new THREE.Plane(UP, 0);
    this.size = watchSize(canvas);
    this.resize();
  }

  buildFloor() {
    const floor = new THREE.Mesh(
      new THREE.PlaneGeometry(400, 400),
      new THREE.MeshBasicMaterial({ color: 0x454c55 }),
    );
    floor.position.z = -0.002;
    this.floor = floor;
    this.scene.add(floor);
    this.grid = floorGrid(30, 1);
    this.scene.add(this.grid);
    const axes = new THREE.AxesHelper(0.6);
    axes.position.z = 0.004;
    this.scene.add(axes);
  }

  buildFigure() {
    const { joints, parents, sites } = this.meta;
    this.jointIndex = Object.fromEntries(joints.map((n, i) => [n, i]));
    this.siteIndex = Object.fromEntries(sites.map((n, i) => [n, i]));
    // Lambert shading where there is no GPU (cheaper per pixel), physically based otherwise.
    const mat = (color, roughness) => (this.software
      ? new THREE.MeshLambertMaterial({ color })
      : new THREE.MeshStandardMaterial({ color, roughness }));
    const mats = {
      mid: mat(0xd9d2c5, 0.6),
      left: mat(0x6fa8ff, 0.55),
      right: mat(0xff8a6f, 0.55),
      joint: mat(0xf4f1ea, 0.4),
    };
    this.figure = new THREE.Group();
    this.scene.add(this.figure);
    const cylinder = new THREE.CylinderGeometry(1, 1, 1, 14, 1);
    const sphere = new THREE.SphereGeometry(1, 18, 12);
    // Bones: every joint to its parent, plus the soles (heel to toe tip) from the sites.
    this.bones = [];
    joints.forEach((name, i) => {
      const p = parents[i];
      if (p < 0) return;
      this.bones.push({ a: ["j", p], b: ["j", i], name, side: side(name) });
    });
    for (const s of ["Left", "Right"]) {
      this.bones.push({ a: ["s", `${s}Heel`], b: ["s", `${s}Extremity`], name: `${s}sole`,
        side: s.toLowerCase() });
      this.bones.push({ a: ["s", `${s}Heel`], b: ["j", `${s}Foot`], name: `${s}Foot`,
        side: s.toLowerCase() });
    }
    for (const bone of this.bones) {
      if (typeof bone.b[1] === "string" && bone.b[0] === "j") bone.b[1] = this.jointIndex[bone.b[1]];
      const r = boneRadius(bone.name);
      bone.mesh = new THREE.Mesh(cylinder, mats[bone.side]);
      bone.r = r;
      this.figure.add(bone.mesh);
    }
    this.jointMeshes = joints.map((name) => {
      let r = 0.045;
      if (/Hand/.test(name)) r = 0.04;
      if (/Foot|Toe/.test(name)) r = 0.034;
      if (name === "Hips") r = 0.09;
      if (name === "Spine") r = 0.09;
      if (name === "Chest") r = 0.095;
      if (name === "Neck") r = 0.07;
      if (name === "Head") r = 0.045;
      if (/Up/.test(name)) r = 0.066;
      if (/Leg$/.test(name)) r = 0.055;
      const m = new THREE.Mesh(sphere, mats.joint);
      m.scale.setScalar(r);
      this.figure.add(m);
      return m;
    });
    this.head = new THREE.Mesh(sphere, mats.mid);
    this.head.scale.set(0.095, 0.085, 0.115);
    this.figure.add(this.head);
    this.shadow = new THREE.Mesh(
      new THREE.CircleGeometry(0.35, 32),
      new THREE.MeshBasicMaterial({ color: 0x000000, transparent: true, opacity: 0.25 }),
    );
    this.shadow.position.z = 0.003;
    this.scene.add(this.shadow);
    this.tmpA = new THREE.Vector3();
    this.tmpB = new THREE.Vector3();
    this.tmpD = new THREE.Vector3();
  }

  point(frame, ref, out) {
    const v = ref[0] === "j" ? frame.jointList[ref[1]] : frame.sites[ref[1]];
    return out.set(v[0], v[1], v[2]);
  }

  setFrame(frame, scale) {
    // frame.jointList: the joints in skeleton order (the page makes it once per frame);
    // frame.sites: the support sites by name.
    const k = scale || 1;
    for (const bone of this.bones) {
      const a = this.point(frame, bone.a, this.tmpA);
      const b = this.point(frame, bone.b, this.tmpB);
      const d = this.tmpD.subVectors(b, a);
      const len = d.length();
      bone.mesh.visible = len > 1e-4;
      if (!bone.mesh.visible) continue;
      bone.mesh.position.addVectors(a, b).multiplyScalar(0.5);
      bone.mesh.quaternion.setFromUnitVectors(Y, d.divideScalar(len));
      bone.mesh.scale.set(bone.r * k, len, bone.r * k);
    }
    frame.jointList.forEach((p, i) => this.jointMeshes[i].position.set(p[0], p[1], p[2]));
    const neck = frame.jointList[this.jointIndex.Neck];
    const head = frame.jointList[this.jointIndex.Head];
    this.tmpA.set(head[0] - neck[0], head[1] - neck[1], head[2] - neck[2]).normalize();
    this.head.position.set(head[0], head[1], head[2]).addScaledVector(this.tmpA, 0.1 * k);
    this.head.quaternion.setFromUnitVectors(UP, this.tmpA);
    this.head.scale.set(0.095 * k, 0.085 * k, 0.115 * k);
    const hips = frame.jointList[0];
    this.shadow.position.x = hips[0];
    this.shadow.position.y = hips[1];
    this.footPrints(frame);
    this.followWalker(hips);
  }

  footPrints(frame) {
    if (this.printRev !== frame.path_rev) {
      this.clearPrints();
      this.printRev = frame.path_rev;
    }
    for (const s of ["left", "right"]) {
      const now = frame.support[s];
      if (now && this.lastSupport[s] === false) this.addPrint(frame, s);
      this.lastSupport[s] = now;
    }
  }

  addPrint(frame, s) {
    const prefix = s === "left" ? "Left" : "Right";
    const heel = frame.sites[`${prefix}Heel`];
    const tip = frame.sites[`${prefix}Extremity`];
    const dx = tip[0] - heel[0];
    const dy = tip[1] - heel[1];
    const len = Math.max(Math.hypot(dx, dy), 0.12);
    let mesh;
    if (this.prints.length >= MAX_PRINTS) {
      mesh = this.prints.shift();
    } else {
      mesh = new THREE.Mesh(
        new THREE.CircleGeometry(0.5, 20),
        new THREE.MeshBasicMaterial({ color: s === "left" ? 0x4f86d9 : 0xd96a4f,
          transparent: true, opacity: 0.7 }),
      );
      this.printGroup.add(mesh);
    }
    mesh.material.color.set(s === "left" ? 0x4f86d9 : 0xd96a4f);
    mesh.position.set((heel[0] + tip[0]) / 2, (heel[1] + tip[1]) / 2, 0.004);
    mesh.rotation.set(0, 0, Math.atan2(dy, dx));
    mesh.scale.set(len, 0.09, 1);
    this.prints.push(mesh);
    this.printCount += 1;
  }

  clearPrints() {
    for (const m of this.prints) {
      this.printGroup.remove(m);
      m.geometry.dispose();
      m.material.dispose();
    }
    this.prints = [];
  }

  followWalker(hips) {
    const here = new THREE.Vector3(hips[0], hips[1], 0);
    if (this.follow && !this.lastFollow) this.setFollow(true, hips);
    if (this.follow && this.lastFollow) {
      // Camera and target move with the walker: the view keeps its offset and angle.
      const d = here.clone().sub(this.lastFollow);
      this.camera.position.add(d);
      this.controls.target.add(d);
      this.controls.update();
    }
    this.lastFollow = here;
    // The grid moves by whole 5 m blocks under the walker, so the floor looks endless.
    this.grid.position.set(5 * Math.round(hips[0] / 5), 5 * Math.round(hips[1] / 5), 0.001);
    this.floor.position.x = Math.round(hips[0] / 10) * 10;
    this.floor.position.y = Math.round(hips[1] / 10) * 10;
  }

  setFollow(on, hips) {
    this.follow = on;
    if (on && hips) {
      // Re-aim at the walker, keeping the camera's offset.
      const offset = this.camera.position.clone().sub(this.controls.target);
      this.controls.target.set(hips[0], hips[1], 0.9);
      this.camera.position.copy(this.controls.target).add(offset);
      this.controls.update();
      this.lastFollow = new THREE.Vector3(hips[0], hips[1], 0);
    }
  }

  setPath(info, editPoints) {
    for (const c of [...this.pathGroup.children]) {
      this.pathGroup.remove(c);
      c.geometry.dispose();
      c.material.dispose();
    }
    const pts = chopped(info.polyline.map((p) => new THREE.Vector3(p[0], p[1], 0.006)), 1.0);
    const line = new THREE.Line(
      new THREE.BufferGeometry().setFromPoints(pts),
      new THREE.LineBasicMaterial({ color: 0xffd166 }),
    );
    this.pathGroup.add(line);
    this.setControlPoints(editPoints);
  }

  setControlPoints(points) {
    for (const c of [...this.pathGroup.children]) {
      if (c.userData.control) {
        this.pathGroup.remove(c);
        c.geometry.dispose();
        c.material.dispose();
      }
    }
    points.forEach((p, i) => {
      const m = new THREE.Mesh(
        new THREE.CylinderGeometry(0.07, 0.07, 0.02, 20),
        new THREE.MeshBasicMaterial({ color: i === 0 ? 0x52c27a : 0xffd166 }),
      );
      m.rotation.x = Math.PI / 2;
      m.position.set(p[0], p[1], 0.01);
      m.userData.control = true;
      this.pathGroup.add(m);
    });
  }

  floorPoint(clientX, clientY) {
    // Raycast from the camera through the pointer onto the ground plane z = 0.
    const rect = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(
      ((clientX - rect.left) / rect.width) * 2 - 1,
      -((clientY - rect.top) / rect.height) * 2 + 1,
    );
    this.raycaster.setFromCamera(ndc, this.camera);
    const hit = new THREE.Vector3();
    return this.raycaster.ray.intersectPlane(this.floorPlane, hit) ? hit : null;
  }

  screenOf(x, y, z = 0) {
    // The pixel (client coordinates) of a world point: tests click on the floor with it.
    const rect = this.canvas.getBoundingClientRect();
    const v = new THREE.Vector3(x, y, z).project(this.camera);
    return { x: rect.left + ((v.x + 1) / 2) * rect.width,
      y: rect.top + ((1 - v.y) / 2) * rect.height };
  }

  adapt(fps) {
    // Called about once a second with the measured frame rate.
    if (this.fixedScale) return;
    let next = this.scale;
    if (fps < 52 && this.scale > 0.5) next = Math.max(0.5, this.scale * 0.85);
    else if (fps >= 58 && this.scale < this.maxScale) next = Math.min(this.maxScale, this.scale * 1.1);
    if (Math.abs(next - this.scale) > 1e-3) {
      this.scale = next;
      this.renderer.setPixelRatio(next);
      this.resize();
    }
  }

  resize() {
    const w = this.size.w || 1;
    const h = this.size.h || 1;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  render() {
    const { w, h } = this.size;
    if (w !== this.width || h !== this.height) {
      this.width = w;
      this.height = h;
      this.resize();
    }
    this.renderer.render(this.scene, this.camera);
  }
}
