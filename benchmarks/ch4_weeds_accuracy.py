"""Chapter 4 accuracy run (full mode): transfer learning vs the end-to-end CNN, synthetic weeds.

Writes the image-folder dataset (200 training images per class, 25 validation and 25
test images per class, the ~80/10/10 split of table 4.1) into the cache, loads it back
with the generic loader, trains both models and prints test accuracy, classification
reports and training time; the results also go to ``out/ch4_weeds_accuracy.json``.

    PYTHONPATH=$PWD python benchmarks/ch4_weeds_accuracy.py [--only transfer|cnn]
"""

from __future__ import annotations

import argparse
import json
import time

import torch

from agbot_lite.config import repo_root, seed_everything
from agbot_lite.datasets.image_folder import load_splits
from agbot_lite.synth.weeds import write_weed_dataset
from agbot_lite.weeds.metrics import report_from_predictions
from agbot_lite.weeds.train import WeedClassifier


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n-train", type=int, default=200)
    parser.add_argument("--cnn-epochs", type=int, default=25)
    parser.add_argument("--cnn-lr", type=float, default=5e-4, help="thesis: 1e-4 (too slow here)")
    parser.add_argument("--cnn-patience", type=int, default=8)
    parser.add_argument("--only", choices=("transfer", "cnn"), default=None)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    seed_everything(0, torch=True)
    root = write_weed_dataset(n_train_per_class=args.n_train, seed=0)
    data = load_splits(root)
    names = data["train"].class_names
    results = {"n_train_per_class": args.n_train, "test_images": len(data["test"])}
    runs = (
        ("transfer", {}),
        ("cnn", {"epochs": args.cnn_epochs, "patience": args.cnn_patience, "lr": args.cnn_lr}),
    )
    for kind, kw in runs:
        if args.only and kind != args.only:
            continue
        t0 = time.perf_counter()
        clf = WeedClassifier(kind, names, progress=False, **kw)
        clf.fit(data["train"].images, data["train"].labels, data["val"].images, data["val"].labels)
        fit_s = time.perf_counter() - t0
        report = report_from_predictions(
            data["test"].labels, clf.predict(data["test"].images), names
        )
        h = clf.history_
        results[kind] = {
            "test_accuracy": report.accuracy,
            "fit_seconds": round(fit_s, 1),
            "epochs": h.epochs,
            "best_epoch": h.best_epoch,
            "train_acc": h.train_acc[h.best_epoch],
            "val_acc": h.val_acc[h.best_epoch],
            "confusion": report.confusion.tolist(),
            "precision": report.precision.round(3).tolist(),
            "recall": report.recall.round(3).tolist(),
            "f1": report.f1.round(3).tolist(),
        }
        print(
            f"== {kind}: test accuracy {report.accuracy:.3f}, fit {fit_s:.0f} s, "
            f"{h.epochs} epochs (best {h.best_epoch})\n{report}\n{report.confusion}",
            flush=True,
        )
        clf.save(repo_root() / "out" / f"ch4_{kind}.pt")
    out = repo_root() / "out" / f"ch4_weeds_accuracy{'_' + args.only if args.only else ''}.json"
    out.write_text(json.dumps(results, indent=1))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
