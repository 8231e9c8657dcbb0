# clutter-v2: clutter-v1's definition, plus what a benchmark of the method (not of the
# simulator) needs (issue #27, docs/benchmarks.md):
# - labels that execute: every grasp label is executed as a grasp trial executes a method's
#   grasp (semgrasp.sim.grasp_validation; at most 8 per object, nearest its middle first) and
#   kept only when the object is lifted and held; the failures are the images' negatives;
# - views like the viewpoint trials' start (s1: top-down from 0.5-0.6 m, 10-22 cm off the
#   pile, the table's edge and the floor in view) in train, val and test;
# - 4x v1's training scenes; semgrasp's forward shader pack (no start-up lookup table);
# - the images' scenes stored (scenes: every scene's settled objects, sim scenes --kind images)
#   and the trials' (sim grasp / sim viewpoint --scenes clutter-v2:SET): settled once, so every
#   machine renders every image and starts every trial from the same state; each file is
#   checked by its sha256.
# `semgrasp synth --benchmark clutter-v2 OUT` regenerates the images and labels bit for bit on
# one machine (any --workers); scene i is drawn from default_rng([seed, i]).
name: clutter-v2
version: 2
seed: 20261223
validate_grasps: true
preset:
  layout: dense,stacked,dense,discrete   # cycled by scene index
  objects: [6, 12]
  oblique_views: 2
  offset_views: 1
  size: [160, 120]                        # width, height (pixels); the trials' camera too
  camera_height: [0.38, 0.5]
  oblique_elevation: [55.0, 75.0]
  oblique_distance: [0.4, 0.5]
  offset_height: [0.5, 0.6]
  offset_distance: [0.10, 0.22]
  fovy_deg: 50.0
  shader: forward
splits:
  train: {scenes: [0, 1440], views: [t, o1, s1]}
  test_iw: {scenes: [0, 360], views: [o2], kind: image}
  val: {scenes: [1440, 1520], views: [t, o1, o2, s1]}
  test: {scenes: [1520, 1680], views: [t, o1, o2, s1], kind: object}
  test_ow: {scenes: [1520, 1680], views: [o2], kind: object}
scenes: {file: clutter-v2/scenes.json.gz, sha256: 17e92adf6a18d549ea96e33600d57160099bd535ba28e5aedc976883282bb7c8}
trials:
  dense-s0: {file: clutter-v2/dense-s0.json.gz, sha256: 60735132ffbb72f1134a2b4e044ce9aa2c14a1b68a834a446ed3601427f678ba}
  dense-s1: {file: clutter-v2/dense-s1.json.gz, sha256: d19ceb4885c961bbdde1c356622e381241ce535baf8bd5f8a67df4ef5ad05317}
  stacked-s0: {file: clutter-v2/stacked-s0.json.gz, sha256: 4e87425fd8ff3b53761adde539c1a7a9ac1b1af77d6786b1ad99de3a82ac3230}
  stacked-s1: {file: clutter-v2/stacked-s1.json.gz, sha256: a28e818a1315c427818af70251bb7aa8cf8fbfddfa3b647db99a27e4c6b24988}
  viewpoint-s0: {file: clutter-v2/viewpoint-s0.json.gz, sha256: e8b989d94768687b46a81630d2396debd0a8d38b52a56a0944480e6c9de7a2dd}
  viewpoint-s1: {file: clutter-v2/viewpoint-s1.json.gz, sha256: 817ae7168e2ce428219951ec7798d2923c5d5c5045d8d2368681ca505b8041c0}
