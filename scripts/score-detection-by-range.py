#!/usr/bin/env python3
# Recall and precision of the shipped detection models on a data set of one range band:
#   build/release/mission/forager export-dataset -o DIR --seed 11 --min-range-m 4 --max-range-m 5
#   scripts/score-detection-by-range.py DIR OUT [MIN_PROBABILITY]
# Runs `forager detect` on every image, grouped by the view's camera pitch (views.csv, 0.05 rad
# bins, the camera model set to the bin's pitch, so the blob's size in metres is right) and by
# folder (file stems repeat across class folders). A labelled sample counts as found when a
# detection of at least MIN_PROBABILITY (default 0.7, perception.min_probability) has its centre
# in the sample's box (4 px margin); it is correct when the class matches.
import collections
import csv
import json
import os
import subprocess
import sys

if len(sys.argv) < 3:
    sys.exit(__doc__ or 'usage: score-detection-by-range.py DATASET OUT [MIN_PROBABILITY]')
ds, out = sys.argv[1], sys.argv[2]
pmin = float(sys.argv[3]) if len(sys.argv) > 3 else 0.7
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
forager = os.path.join(root, 'build/release/mission/forager')
pitch = {r['file']: float(r['camera_pitch_rad']) for r in csv.DictReader(open(f'{ds}/views.csv'))}
labels = collections.defaultdict(list)
for r in csv.DictReader(open(f'{ds}/labels.csv')):
    if int(r['x_min']) >= 0:
        labels[r['file']].append(r)
groups = collections.defaultdict(list)
for f, p in pitch.items():
    groups[(round(p / 0.05) * 0.05, os.path.dirname(f))].append(f)
tp = fp = fn = wrong_class = 0
for (b, d), files in sorted(groups.items()):
    od = f'{out}/{b:.2f}/{d}'
    os.makedirs(od, exist_ok=True)
    subprocess.run([forager, 'detect', *[f'{ds}/{f}' for f in files], '-o', od,
                    '--config', os.path.join(root, 'config/rover.yaml'),
                    '--min-probability', str(pmin),
                    '--set', f'cameras.camera_0.mount.pitch_rad={b:.3f}'],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=root)
    for f in files:
        js = json.load(open(f'{od}/{os.path.splitext(os.path.basename(f))[0]}.json'))
        dets = [x for x in js['detections'] if x['probability'] >= pmin]
        used = set()
        for lab in labels[f]:
            hit = None
            for i, x in enumerate(dets):
                cx, cy = x['centre']
                if i not in used and int(lab['x_min']) - 4 <= cx <= int(lab['x_max']) + 4 and \
                        int(lab['y_min']) - 4 <= cy <= int(lab['y_max']) + 4:
                    hit = i
                    break
            if hit is None:
                fn += 1
            else:
                used.add(hit)
                if dets[hit]['class'] == lab['class']:
                    tp += 1
                else:
                    wrong_class += 1
        fp += len(dets) - len(used)
n = tp + fn + wrong_class
print(f'{ds}: labelled {n}, correct {tp}, wrong class {wrong_class}, missed {fn}, false {fp}; '
      f'recall {tp / n:.3f}, precision {tp / max(1, tp + fp + wrong_class):.3f}')
