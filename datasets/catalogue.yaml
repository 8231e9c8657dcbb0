# The object catalogue of semgrasp's synthetic clutter: everyday-like objects made of primitives.
#
# Units: metres, kilograms per cubic metre, RGB in [0, 1]. Sizes are full extents sampled
# uniformly from [low, high]. Part frames follow SAPIEN's primitives: a cylinder's or capsule's
# axis is its local x; a box's extents are along x, y, z.
#
# part fields:
#   shape: box | cylinder | sphere | capsule
#   size:  box {x, y, z}; cylinder/capsule {length, diameter}; sphere {diameter}
#   attach (optional): {to: INDEX, side: +x|-x|+y|-y|+z|-z} places the part so that it touches
#          the side of an earlier part (centres aligned on the other two axes)
#   graspable (optional, default true): whether grasps are generated on this part
# class fields:
#   colours: base colours, one chosen per object and jittered by colour_jitter (per channel)
#   texture: plain | stripes | checker | speckle (pattern painted on the base colour)
#   roughness, metallic: ranges for the render material
#   density: kg/m^3 (mass = density x volume of the parts)
#   friction: range of the static friction coefficient (dynamic = 0.8 x static)
classes:
  - name: tea_box
    parts:
      - {shape: box, size: {x: [0.065, 0.085], y: [0.035, 0.05], z: [0.12, 0.16]}}
    colours: [[0.85, 0.20, 0.12], [0.95, 0.80, 0.15], [0.20, 0.45, 0.85]]
    colour_jitter: 0.08
    texture: stripes
    roughness: [0.5, 0.8]
    metallic: [0.0, 0.0]
    density: 250
    friction: [0.5, 0.8]
  - name: small_box
    parts:
      - {shape: box, size: {x: [0.05, 0.08], y: [0.04, 0.06], z: [0.03, 0.05]}}
    colours: [[0.90, 0.90, 0.85], [0.30, 0.70, 0.40], [0.80, 0.40, 0.70]]
    colour_jitter: 0.08
    texture: checker
    roughness: [0.4, 0.8]
    metallic: [0.0, 0.0]
    density: 300
    friction: [0.5, 0.8]
  - name: can
    parts:
      - {shape: cylinder, size: {length: [0.09, 0.12], diameter: [0.055, 0.068]}}
    colours: [[0.80, 0.10, 0.10], [0.15, 0.35, 0.75], [0.85, 0.85, 0.88]]
    colour_jitter: 0.06
    texture: stripes
    roughness: [0.2, 0.4]
    metallic: [0.5, 0.9]
    density: 900
    friction: [0.4, 0.6]
  - name: bottle
    parts:
      - {shape: cylinder, size: {length: [0.14, 0.18], diameter: [0.055, 0.07]}}
      - {shape: cylinder, size: {length: [0.03, 0.05], diameter: [0.022, 0.03]}, attach: {to: 0, side: +x}}
    colours: [[0.30, 0.75, 0.35], [0.25, 0.55, 0.85], [0.92, 0.92, 0.95]]
    colour_jitter: 0.06
    texture: plain
    roughness: [0.05, 0.3]
    metallic: [0.0, 0.1]
    density: 500
    friction: [0.4, 0.6]
  - name: ball
    parts:
      - {shape: sphere, size: {diameter: [0.05, 0.075]}}
    colours: [[0.95, 0.55, 0.10], [0.90, 0.90, 0.20], [0.20, 0.60, 0.90]]
    colour_jitter: 0.08
    texture: speckle
    roughness: [0.4, 0.9]
    metallic: [0.0, 0.0]
    density: 200
    friction: [0.6, 0.9]
  - name: cup
    parts:
      - {shape: cylinder, size: {length: [0.08, 0.10], diameter: [0.07, 0.085]}}
      - {shape: box, size: {x: [0.035, 0.05], y: [0.008, 0.012], z: [0.02, 0.03]}, attach: {to: 0, side: +z}, graspable: false}
    colours: [[0.95, 0.95, 0.92], [0.85, 0.30, 0.25], [0.30, 0.30, 0.35]]
    colour_jitter: 0.05
    texture: plain
    roughness: [0.1, 0.4]
    metallic: [0.0, 0.0]
    density: 700
    friction: [0.5, 0.8]
  - name: ruler
    parts:
      - {shape: box, size: {x: [0.18, 0.25], y: [0.025, 0.035], z: [0.003, 0.006]}}
    colours: [[0.90, 0.85, 0.60], [0.75, 0.80, 0.85], [0.95, 0.95, 0.95]]
    colour_jitter: 0.05
    texture: stripes
    roughness: [0.3, 0.6]
    metallic: [0.0, 0.3]
    density: 1200
    friction: [0.4, 0.7]
  - name: pen
    parts:
      - {shape: capsule, size: {length: [0.12, 0.15], diameter: [0.009, 0.012]}}
    colours: [[0.10, 0.20, 0.70], [0.10, 0.10, 0.10], [0.80, 0.10, 0.10]]
    colour_jitter: 0.05
    texture: plain
    roughness: [0.2, 0.5]
    metallic: [0.0, 0.4]
    density: 1100
    friction: [0.4, 0.7]
  - name: marker
    parts:
      - {shape: cylinder, size: {length: [0.11, 0.14], diameter: [0.016, 0.022]}}
      - {shape: cylinder, size: {length: [0.02, 0.03], diameter: [0.018, 0.024]}, attach: {to: 0, side: +x}}
    colours: [[0.15, 0.65, 0.25], [0.90, 0.75, 0.10], [0.55, 0.20, 0.70]]
    colour_jitter: 0.05
    texture: plain
    roughness: [0.3, 0.6]
    metallic: [0.0, 0.0]
    density: 900
    friction: [0.4, 0.7]
  - name: block
    parts:
      - {shape: box, size: {x: [0.035, 0.05], y: [0.035, 0.05], z: [0.035, 0.05]}}
    colours: [[0.90, 0.20, 0.20], [0.20, 0.75, 0.30], [0.20, 0.35, 0.90], [0.95, 0.85, 0.15]]
    colour_jitter: 0.06
    texture: plain
    roughness: [0.5, 0.8]
    metallic: [0.0, 0.0]
    density: 600
    friction: [0.6, 0.9]
  - name: soap
    parts:
      - {shape: box, size: {x: [0.08, 0.10], y: [0.05, 0.06], z: [0.025, 0.035]}}
    colours: [[0.95, 0.75, 0.80], [0.75, 0.90, 0.95], [0.95, 0.95, 0.80]]
    colour_jitter: 0.04
    texture: speckle
    roughness: [0.3, 0.6]
    metallic: [0.0, 0.0]
    density: 1000
    friction: [0.3, 0.5]
  - name: hammer
    parts:
      - {shape: cylinder, size: {length: [0.16, 0.22], diameter: [0.022, 0.03]}}
      - {shape: box, size: {x: [0.022, 0.03], y: [0.08, 0.10], z: [0.022, 0.03]}, attach: {to: 0, side: +x}}
    colours: [[0.55, 0.35, 0.20], [0.85, 0.25, 0.10], [0.20, 0.20, 0.22]]
    colour_jitter: 0.05
    texture: plain
    roughness: [0.3, 0.7]
    metallic: [0.0, 0.5]
    density: 900
    friction: [0.5, 0.8]
  - name: screwdriver
    parts:
      - {shape: cylinder, size: {length: [0.08, 0.10], diameter: [0.025, 0.032]}}
      - {shape: cylinder, size: {length: [0.07, 0.10], diameter: [0.005, 0.007]}, attach: {to: 0, side: +x}, graspable: false}
    colours: [[0.90, 0.75, 0.10], [0.85, 0.15, 0.15], [0.15, 0.40, 0.80]]
    colour_jitter: 0.05
    texture: stripes
    roughness: [0.3, 0.6]
    metallic: [0.0, 0.2]
    density: 900
    friction: [0.5, 0.8]
  - name: sponge
    parts:
      - {shape: box, size: {x: [0.09, 0.11], y: [0.06, 0.07], z: [0.03, 0.045]}}
    colours: [[0.95, 0.85, 0.25], [0.35, 0.75, 0.35], [0.95, 0.55, 0.20]]
    colour_jitter: 0.05
    texture: speckle
    roughness: [0.8, 1.0]
    metallic: [0.0, 0.0]
    density: 80
    friction: [0.8, 1.0]
