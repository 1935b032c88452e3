"""Quickstart: BVH in, a style translation out, rendered to MP4.

Notebook-style: each ``# %%`` cell runs on its own in Jupyter or VS Code,
or run the whole file:

    PYTHONPATH=clients/python:build/release/clients/python/gen \\
      python3 clients/python/examples/quickstart.py --bvh-dir ../shared/data/bandai1 \\
      --data-dir /path/to/model/data_dir --out /tmp/quickstart

Service addresses come from $TOONSTYLE_EXTRACTOR, $TOONSTYLE_MODEL and
$TOONSTYLE_RENDERER (default 127.0.0.1:50051-50053); --data-dir is the
model service's --data_dir, to read the trained matrices with numpy
(optional). Set TOONSTYLE_TOKEN / TOONSTYLE_CA_FILE for a secured service.
"""

# %% Setup
import argparse
import os
import sys

import numpy as np

import toonstyle

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--bvh-dir", default=os.path.join(
    os.environ.get("TOONSTYLE_SHARED_DIR", "../shared"), "data", "bandai1"))
parser.add_argument("--data-dir", default=None, help="the model service's --data_dir")
parser.add_argument("--out", default="quickstart-out")
parser.add_argument("--frames", type=int, default=30, help="frames to render")
args = parser.parse_args()
os.makedirs(args.out, exist_ok=True)

client = toonstyle.Client(token=os.environ.get("TOONSTYLE_TOKEN"),
                          ca_file=os.environ.get("TOONSTYLE_CA_FILE"), timeout=60)
for service in ("extractor", "model", "renderer"):
    print(f"{service:9s} {client.addresses[service]:22s} {client.health(service)}")

# %% Import BVH clips: two styles (characters) doing two motions
clips = {}
for style in ("active", "tired"):
    for motion in ("walk", "bow"):
        path = os.path.join(args.bvh_dir, f"dataset-1_{motion}_{style}_001.bvh")
        clips[style, motion] = client.import_motion(path, character=style, motion_class=motion)
        seq = clips[style, motion]
        print(f"{style:7s} {motion:5s} {seq.num_frames:4d} frames at {seq.fps:g} fps, "
              f"points {seq.points.shape}")

# %% A dataset, and a small model trained with a progress bar
client.add_sequences("quickstart", clips.values())


def bar(p):
    width = 30
    done = int(width * p.fraction)
    sys.stdout.write(f"\r  {p.job.stage:18s} [{'#' * done}{'.' * (width - done)}] "
                     f"objective {p.objective:10.4f}")
    sys.stdout.flush()


job = client.train("quickstart", "quickstart", progress=bar, rank=8, max_iter=60,
                   pooled_iter=60)
print(f"\njob {job.id}: {job.state}, model quickstart version {job.version}")

# %% The factor matrices, read straight from the model repository
if args.data_dir:
    files = toonstyle.load_model_files(os.path.join(args.data_dir, "models"), "quickstart",
                                       job.version)
    for name in files.characters:
        v = files.style_weights(name)
        print(f"V[{name}] {v.shape}, sparsity {np.mean(v < 1e-9):.2f}")
    print("U (all training codes)", files["U"].shape)

# %% Translate active's walk into tired's style; its codes too
source = clips["active", "walk"]
translated = client.translate("quickstart", source, target_character="tired")
codes = client.encode("quickstart", source)
shift = np.nanmean(np.linalg.norm(translated.points - source.points, axis=2))
print(f"translated {translated.num_frames} frames, mean key point shift {shift:.2f} "
      f"{translated.unit or 'units'}; codes {codes.shape}")

# %% Render source | translation | tired's own walk, side by side
n = args.frames


def head(seq):
    return toonstyle.Sequence(points=seq.points[:n], fps=seq.fps, character=seq.character,
                              space=seq.space, unit=seq.unit)


out = client.render(head(source), os.path.join(args.out, "quickstart.mp4"),
                    panels=[head(translated), head(clips["tired", "walk"])],
                    titles=["active walk", "as tired", "tired walk"], width=240, height=240,
                    progress=lambda p: print(f"\r  render {p.frames_done}/{p.frames_total}",
                                             end=""))
print(f"\nwrote {out} ({os.path.getsize(out)} bytes)")
client.close()
