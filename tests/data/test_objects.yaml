# Small object set for the tests: shapes chosen so that each physical case is clear-cut.
objects:
  - name: cup                  # the paper's green-tea-cup analogue
    shape: cylinder
    size: [0.035, 0.05]
    mass: 0.215
    friction: 0.8
  - name: heavy_slippery       # 400 g at mu 0.25: two pads need 2 * 0.25 * F >= 3.9 N, F >= 7.8 N
    shape: box
    size: [0.03, 0.03, 0.06]
    mass: 0.4
    friction: 0.25
  - name: tall_box             # 12 cm tall, 300 g, mu 0.42: 4 N holds only with full gel contact
    shape: box
    size: [0.02, 0.02, 0.06]
    mass: 0.3
    friction: 0.42
  - name: ball
    shape: sphere
    size: [0.03]
    mass: 0.1
    friction: 0.8
  - name: soft_ball
    shape: sphere
    size: [0.03]
    mass: 0.1
    friction: 0.8
    softness: 0.9
  - name: marble               # small enough that its contact patch stays inside the view
    shape: sphere
    size: [0.012]
    mass: 0.05
    friction: 0.8
