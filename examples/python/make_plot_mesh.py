"""cedar from Python: make a CDR of the test ball, plot a slice of it next to the exact signed
distance, and mesh it.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/make_plot_mesh.py OUT_DIR

Writes OUT_DIR/ball_slice.png (three panels: the CDR's certified distances at the cell centres,
the exact distance, and the union-of-balls claims on a fine grid of points) and OUT_DIR/ball.stl.
Run by the test suite (ctest -R examples.python).
"""
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cedar  # noqa: E402

EXAMPLES = pathlib.Path(__file__).resolve().parents[1]


def main(out_dir):
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scene_path = EXAMPLES / "ball.json"
    scene = cedar.load_scene(str(scene_path))
    ball = json.loads(scene_path.read_text())["shape"]["ball"]
    centre, radius = np.array(ball["center"], dtype=float), float(ball["radius"])

    cdr = cedar.make(scene, res=2, delta=2.0)  # sigma 0.5 mm, delta 2 mm, 8 bits
    report = cedar.check(cdr, scene)
    print(f"{cdr}: consistent {report['consistent']['violated'] == 0}, "
          f"correct {report['correct']['violated'] == 0}")

    # The slice through the centre, across z: numpy order (z, y, x).
    k = cdr.shape[0] // 2
    z = cdr.origin[2] + cdr.sigma * (k + 0.5)
    certified = cdr.distances()[k]
    ny, nx = certified.shape
    x = cdr.origin[0] + cdr.sigma * (np.arange(nx) + 0.5)
    y = cdr.origin[1] + cdr.sigma * (np.arange(ny) + 0.5)
    xx, yy = np.meshgrid(x, y)
    exact = np.sqrt((xx - centre[0]) ** 2 + (yy - centre[1]) ** 2 + (z - centre[2]) ** 2) - radius
    exact = np.clip(exact, -cdr.delta, cdr.delta)
    # Claims on points four times finer than the cells.
    fx = np.linspace(x[0] - cdr.sigma / 2, x[-1] + cdr.sigma / 2, 4 * nx)
    fy = np.linspace(y[0] - cdr.sigma / 2, y[-1] + cdr.sigma / 2, 4 * ny)
    fxx, fyy = np.meshgrid(fx, fy)
    points = np.stack([fxx.ravel(), fyy.ravel(), np.full(fxx.size, z)], axis=1)
    claims = cdr.claims_at(points).reshape(fxx.shape)

    extent = [cdr.origin[0], cdr.origin[0] + nx * cdr.sigma,
              cdr.origin[1], cdr.origin[1] + ny * cdr.sigma]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.4), constrained_layout=True)
    panels = [(certified, "CDR: certified distance at centres"),
              (exact, "exact signed distance (clipped to ±δ)"),
              (claims, "claims_at: union of balls, 4× finer")]
    for ax, (data, title) in zip(axes, panels):
        im = ax.imshow(data, origin="lower", extent=extent, cmap="RdBu_r",
                       vmin=-cdr.delta, vmax=cdr.delta)
        ax.add_patch(plt.Circle(centre[:2], np.sqrt(max(radius**2 - (z - centre[2]) ** 2, 0)),
                                fill=False, color="green", lw=1))
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("x (mm)")
    axes[0].set_ylabel("y (mm)")
    fig.colorbar(im, ax=axes, shrink=0.8, label="signed distance (mm)")
    fig.suptitle(f"ball r = {radius:g} mm, slice z = {z:g} mm, σ = {cdr.sigma:g} mm, "
                 f"δ = {cdr.delta:g} mm")
    fig.savefig(out / "ball_slice.png", dpi=80)

    vertices, faces = cedar.to_mesh(cdr)
    error = np.linalg.norm(vertices - centre, axis=1) - radius
    cedar.write_mesh(str(out / "ball.stl"), vertices, faces)
    print(f"mesh: {len(vertices)} vertices, {len(faces)} triangles, "
          f"vertex error {error.min():+.5f} .. {error.max():+.5f} mm; "
          f"wrote {out / 'ball_slice.png'} and {out / 'ball.stl'}")
    # Every claim holds for the exact distance (the example checks what it shows).
    said = claims != 0
    fine_exact = np.sqrt((fxx - centre[0]) ** 2 + (fyy - centre[1]) ** 2
                         + (z - centre[2]) ** 2) - radius
    assert np.all(np.abs(fine_exact[said]) >= np.abs(claims[said]) - 1e-12)
    assert np.all(np.sign(fine_exact[said]) == np.sign(claims[said]))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: make_plot_mesh.py OUT_DIR")
    main(sys.argv[1])
