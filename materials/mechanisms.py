"""The physical mechanisms a concrete adds to the paper's Table 1 links, as the engine builds
them: pure numpy, no YADE. Each is off at its default; the parameters live in the material set
(materials/params.py: MaterialSet.SCHEMA, units there). The numpy reference
(postprocess.reference_law) implements the same rules on its own.

  tension softening (fracture_energy G_f > 0): a tension cut-off leaves a cohesive (bridging)
      crack: while it is open less than w_c = 2 G_f A / T beyond the cut-off opening T / kn it
      carries the normal traction T (1 - w / w_c) along its envelope (secant unloading to zero
      opening, nothing in shear while open, friction when closed), so the work of separation of
      a link is G_f times its area A. Its separation length grows to at least the end of bridging.
  meso-structure (aggregates): circles of aggregate (diameters uniform in a range, placed at
      random without overlap up to a volume fraction) in a mortar; a link with both disk centres
      in one aggregate is stiffer and stronger (stiffness_ratio, strength_ratio), a link that
      crosses an aggregate boundary is the interfacial transition zone (ITZ) with the mortar's
      stiffness and itz_factor x its strength.
  shrinkage pre-cracking (precracked_fraction): this fraction of the links, drawn at random,
      starts cracked (Table 1's after-failure rows: friction only, no cohesion).
"""
import numpy as np

MORTAR, AGGREGATE, ITZ = 0, 1, 2
PLACEMENT_TRIES = 20000   # random positions tried per aggregate before the fraction is declared unreachable


def aggregate_circles(width, height, agg, rng):
    """[k, 3] array of (x, y, r) in metres, non-overlapping, inside the specimen: largest first
    (as a grading curve is filled), diameters uniform in agg['diameter'] (mm), until their area
    reaches agg['volume_fraction'] of the specimen (a 2D section: area fraction = volume fraction)."""
    dmin, dmax = (d * 1e-3 for d in agg["diameter"])
    target = agg["volume_fraction"] * width * height
    circles, area = [], 0.0
    while area < target:
        r = 0.5 * (dmax - rng.random() * (dmax - dmin))
        for _ in range(PLACEMENT_TRIES):
            x, y = r + rng.random() * (width - 2 * r), r + rng.random() * (height - 2 * r)
            if all((x - cx) ** 2 + (y - cy) ** 2 >= (r + cr) ** 2 for cx, cy, cr in circles):
                break
        else:
            raise ValueError(f"aggregates: only {area / (width * height):.3f} of the area could be filled "
                             f"with diameters {agg['diameter']} mm (asked {agg['volume_fraction']})")
        circles.append((x, y, r))
        area += np.pi * r * r
    return np.array(circles).reshape(-1, 3)


def inside_which(xy, circles):
    """Index of the aggregate each point lies in, -1 for the mortar."""
    out = np.full(len(xy), -1)
    for j, (cx, cy, r) in enumerate(circles):
        out[np.hypot(xy[:, 0] - cx, xy[:, 1] - cy) < r] = j
    return out


def link_classes(xy, links, circles):
    """MORTAR, AGGREGATE (both ends in one aggregate) or ITZ (the ends in different phases or aggregates)."""
    w = inside_which(np.asarray(xy, float), circles)
    a, b = w[links[:, 0]], w[links[:, 1]]
    return np.where((a == b) & (a >= 0), AGGREGATE, np.where(a == b, MORTAR, ITZ))


def class_factors(classes, agg):
    """(stiffness factor, strength factor) per link for its class."""
    stiff = np.where(classes == AGGREGATE, agg["stiffness_ratio"], 1.0)
    strong = np.select([classes == AGGREGATE, classes == ITZ], [agg["strength_ratio"], agg["itz_factor"]], 1.0)
    return stiff, strong


def precracked(n, fraction, rng):
    """Which of n links start cracked (shrinkage): each with probability `fraction`."""
    return rng.random(n) < fraction


def bridging_length(T, area, fracture_energy):
    """w_c (m) of each link (T a number or an array): the opening beyond the cut-off at which the
    bridging traction is gone."""
    return 2.0 * fracture_energy * area / T


def bridging_force(opening, opening_max, T, kn, w_c):
    """(Tensile force > 0 of a bridging crack at this opening, whether its bridging has ended), the
    opening an elongation from the bonded length, opening_max the largest so far (>= T / kn)."""
    env = T * (1.0 - (opening_max - T / kn) / w_c)
    if env <= 0.0:
        return 0.0, True
    return (env * opening / opening_max if opening > 0.0 else 0.0), False


def strength_factors(n, cov, seed):
    """Physical randomness: one factor per link, normal with this CoV, truncated at 3 sigma."""
    from materials.seeds import stream
    return np.clip(1.0 + cov * stream(seed, "strength").standard_normal(n), max(1 - 3 * cov, 0.05), 1 + 3 * cov)


def link_setup(mat, strength_cov, seed, xy, width, height):
    """(links -> the per-link arrays Table1Law takes, the aggregate circles) of a material set on
    disks at xy (m) in a width x height specimen (m), drawn from the case seed's streams."""
    from materials.seeds import stream
    circles = (aggregate_circles(width, height, mat.aggregates, stream(seed, "aggregates"))
               if mat.aggregates else np.zeros((0, 3)))

    def setup(links):
        n = len(links)
        out = {"strength": strength_factors(n, strength_cov, seed)}
        if mat.aggregates:
            stiff, strong = class_factors(link_classes(xy, links, circles), mat.aggregates)
            out["stiffness"], out["strength"] = stiff, out["strength"] * strong
        if mat.precracked_fraction > 0:
            out["precracked"] = precracked(n, mat.precracked_fraction, stream(seed, "precracks"))
        return out
    return setup, circles


def check_aggregates(mat, width, height, seed, source):
    """A ConfigError naming the field when the set's aggregates cannot be placed in this specimen
    (width, height in m), before any run."""
    from materials.errors import ConfigError
    from materials.seeds import stream
    if not mat.aggregates:
        return
    if mat.aggregates["diameter"][1] * 1e-3 >= min(width, height):
        raise ConfigError(source, "aggregates.diameter", f"grains smaller than the specimen ({min(width, height) * 1e3:g} mm)",
                          mat.aggregates["diameter"])
    try:
        aggregate_circles(width, height, mat.aggregates, stream(seed, "aggregates"))
    except ValueError as e:
        raise ConfigError(source, "aggregates.volume_fraction", f"a fraction the grains can fill ({e})",
                          mat.aggregates["volume_fraction"]) from None
