# Object library: the one definition of every movable object type.
# Each object is a set of vertical prisms ("parts") in its own frame O: origin
# on the support plane below the object's reference point, z up. The plant
# gets one collision + visual primitive per part; the planners get the
# footprint (union of the parts' sections), the height and the physical
# parameters below. Sizes in metres, masses in kg.
#
#   kind: box       size: [size_x, size_y]    (centred at xy)
#   kind: cylinder  size: [radius]            (axis along z, at xy)
#   z: [bottom, top] above the support plane
#
# pressure: the support-pressure distributions the object may have
#   (uniform, rim, centre); planners are conservative over all of them.
# mu_c: [low, high] range of hand-object Coulomb friction.
# calibration (optional): a `drake-push calibrate pushes` file, relative to this
#   folder; its calibrated centre of friction, c and mu_c intervals then replace
#   pressure and mu_c in the planners (docs/calibration.md).
object_types:
  juice_bottle:
    parts: [{kind: cylinder, size: [0.035], z: [0.0, 0.20]}]
    mass: 0.45
    pressure: [rim, uniform, centre]
    mu_c: [0.3, 0.6]
    mu_support: 0.4
    graspable: true
    liftable: true
    rgba: [0.95, 0.55, 0.10, 1.0]
  soda_can:
    parts: [{kind: cylinder, size: [0.033], z: [0.0, 0.122]}]
    mass: 0.37
    pressure: [rim, uniform, centre]
    mu_c: [0.2, 0.5]
    mu_support: 0.35
    graspable: true
    liftable: true
    rgba: [0.80, 0.05, 0.05, 1.0]
  poptart_box:
    parts: [{kind: box, size: [0.04, 0.06], z: [0.0, 0.15]}]
    mass: 0.25
    pressure: [rim, uniform, centre]
    mu_c: [0.3, 0.6]
    mu_support: 0.4
    graspable: true
    liftable: true
    rgba: [0.20, 0.45, 0.90, 1.0]
  large_box:
    # 0.30 m across: wider than the BarrettHand can enclose.
    parts: [{kind: box, size: [0.22, 0.30], z: [0.0, 0.25]}]
    mass: 1.2
    pressure: [rim, uniform, centre]
    mu_c: [0.3, 0.6]
    mu_support: 0.4
    graspable: false
    liftable: false
    rgba: [0.65, 0.50, 0.30, 1.0]
  dumbbell:
    # A hex dumbbell standing on its plates' flats, seen from above: two
    # plates joined by a bar (a non-convex footprint). Too heavy to lift.
    parts:
      - {kind: box, size: [0.06, 0.11], xy: [-0.11, 0.0], z: [0.0, 0.11]}
      - {kind: box, size: [0.06, 0.11], xy: [0.11, 0.0], z: [0.0, 0.11]}
      - {kind: box, size: [0.16, 0.03], xy: [0.0, 0.0], z: [0.04, 0.07]}
    mass: 5.0
    pressure: [uniform, rim]
    mu_c: [0.3, 0.6]
    mu_support: 0.5
    graspable: false
    liftable: false
    rgba: [0.25, 0.25, 0.28, 1.0]
  salt_shaker:
    # The small search target (thesis ch. 5 hides a battery pack / salt shaker).
    parts: [{kind: cylinder, size: [0.02], z: [0.0, 0.09]}]
    mass: 0.12
    pressure: [rim, uniform, centre]
    mu_c: [0.3, 0.6]
    mu_support: 0.4
    graspable: true
    liftable: true
    rgba: [0.90, 0.90, 0.95, 1.0]
  battery_pack:
    parts: [{kind: box, size: [0.025, 0.05], z: [0.0, 0.10]}]
    mass: 0.15
    pressure: [rim, uniform, centre]
    mu_c: [0.3, 0.6]
    mu_support: 0.4
    graspable: true
    liftable: true
    rgba: [0.10, 0.70, 0.30, 1.0]
