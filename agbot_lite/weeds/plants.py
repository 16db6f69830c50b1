"""Crop versus weed on real plant patches: dihedral views, a transfer classifier, persistence.

A top-view plant has no "up": its patch rotated by 90 degrees or mirrored is still the same
plant.  :func:`dihedral_views` gives the 8 such views (4 rotations x mirror), exactly,
without the interpolation and border artefacts of arbitrary-angle rotation.  They serve
twice: as training augmentation (8 copies of every patch) and as **test-time
augmentation** (the class probabilities averaged over the 8 views of a test patch).

:class:`PlantClassifier` (scikit-learn conventions: constructor stores, ``fit``,
``predict_proba``, ``predict``, ``save``/``load``) has two kinds:

``"transfer"``
    the ImageNet EfficientNet-Lite0 (:mod:`agbot_lite.weeds.models`), frozen, turns every
    view into its 1280-d pooled embedding; a standardised L2-regularised logistic
    regression (``sklearn.linear_model.LogisticRegression``, strength ``C``) is the new
    head.  The embedding is computed once per view, so training is one backbone pass
    over 8 x N patches plus a convex fit (no learning rate to collapse).  With
    ``layers=("head", "block14")`` the same pass also pools a mid-level block, which gets
    its own head; the context stage then weighs both logits (stacking).
``"cnn"``
    the thesis's model-1 (:class:`~agbot_lite.weeds.models.EndToEndCNN`) trained from
    scratch by :class:`~agbot_lite.weeds.train.WeedClassifier` with its random
    rotation/shift/zoom/flip augmentation; prediction also averages the 8 views.

:func:`plant_map` classifies every blob of a segmented image (whole-image crop/weed map),
:func:`match_plants` scores it per annotated plant (weed precision / recall) and
:func:`spray_area` gives the area a spot sprayer covers (herbicide relative to blanket).

The saved file (``torch.save``, loaded with ``weights_only=True``) holds the class names,
the patch geometry, the weights, and optionally a pixel vegetation model
(:class:`agbot_lite.vision.learned_vegetation.PixelVegetationModel`) so that one file
carries everything ``weeds-eval`` needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from agbot_lite.vision.checks import Interval, check_class_names, validate_params

FORMAT = "agbot_lite.plant_classifier"
FORMAT_VERSION = 3
#: Older file versions :meth:`PlantClassifier.load` still reads (version 1: no context;
#: version 2: one backbone layer).
READABLE_VERSIONS = (1, 2, 3)
KINDS = ("transfer", "cnn")
#: Backbone layers a "transfer" first stage can read: the 1280-d pooled head ("head") and
#: the pooled output of MBConv block 14 (0-based; the last 192-channel block, stride 32),
#: whose mid-level texture and vein features the head has partly abstracted away.
LAYER_BLOCKS = {"head": None, "block14": 14}
#: The layers ``weeds-train`` uses on CWFID folders, each with its own logistic head whose
#: logit the context stage weighs (grouped CV on the 39 shared images: docs/weeds.md).
CWFID_LAYERS = ("head", "block14")
#: ``context_C`` of ``weeds-train`` on CWFID folders (docs/weeds.md).
CWFID_CONTEXT_C = 0.1


def dihedral_views(images: np.ndarray) -> list[np.ndarray]:
    """The 8 dihedral views of (N, S, S, 3) square images: rotations by 0/90/180/270
    degrees, each also mirrored left-right.  View 0 is the input itself.

    Parameters
    ----------
    images : numpy.ndarray
        ``(N, S, S, C)`` square images.

    Returns
    -------
    list of numpy.ndarray
        8 contiguous arrays of the input's shape.

    Raises
    ------
    ValueError
        Images that are not a square batch.
    """
    images = np.asarray(images)
    if images.ndim != 4 or images.shape[1] != images.shape[2]:
        raise ValueError(f"need square images (N, S, S, C), got shape {images.shape}")
    views = []
    for k in range(4):
        rotated = np.rot90(images, k, axes=(1, 2))
        views += [np.ascontiguousarray(rotated), np.ascontiguousarray(rotated[:, :, ::-1])]
    return views


def image_folds(groups: np.ndarray, n_folds: int):
    """Grouped folds over images: yields (train, test) index arrays such that no image
    (``groups`` value) has plants on both sides (``sklearn.model_selection.GroupKFold``,
    at most one fold per image).

    Parameters
    ----------
    groups : numpy.ndarray
        ``(N,)`` source image of each plant (at least two distinct values).
    n_folds : int
        Folds (at most the number of images).

    Yields
    ------
    train, test : numpy.ndarray
        Index arrays into ``groups``.

    Raises
    ------
    ValueError
        Plants from fewer than two images, or ``n_folds < 2``.
    """
    from sklearn.model_selection import GroupKFold

    if isinstance(n_folds, bool) or not isinstance(n_folds, (int, np.integer)) or n_folds < 2:
        raise ValueError(f"n_folds must be an integer >= 2, got {n_folds!r}")
    groups = np.asarray(groups)
    n_groups = len(np.unique(groups))
    if n_groups < 2:
        raise ValueError(f"grouped folds need plants from at least two images, got {n_groups}")
    yield from GroupKFold(min(int(n_folds), n_groups)).split(groups, groups, groups)


class PlantClassifier:
    """Classify square plant patches (crop / weed, or any named classes).

    Parameters
    ----------
    kind : {"transfer", "cnn"}, default="transfer"
        Frozen EfficientNet-Lite0 + logistic regression, or model-1 from scratch.
    class_names : sequence of str, default=("crop", "weed")
        Class names, index order of the labels (at least two distinct non-empty strings).
    C : float, default=0.01
        Inverse L2 strength of the logistic-regression head on standardised features
        ("transfer"), finite and > 0; chosen by grouped cross-validation on CWFID (see
        docs/weeds.md).
    class_weight : {"balanced", None}, default=None
        Class weights of the head; "balanced" counters CWFID's 1 : 2 crop : weed ratio
        (in grouped CV on CWFID it did not raise the accuracy, so it is off by default).
    augment : bool, default=True
        Train on the 8 dihedral views of every patch ("transfer"); False: the patches as
        given (8 times less backbone work, for quick demonstrations).
    tta : bool, default=True
        Average the class probabilities over the 8 dihedral views at prediction.
    context : sequence of str, default=()
        Context features (names from
        :data:`agbot_lite.weeds.plant_context.CONTEXT_NAMES`) for a second stage
        ("transfer" only): a standardised logistic regression on these features of the
        plant plus the logit of the first stage's (patch) weed probability.  Empty: the
        patch classifier alone.  With context, ``fit`` and ``predict_proba`` need the
        plants' :class:`~agbot_lite.weeds.plant_context.PlantSites`; the first-stage
        probabilities the second stage trains on are out-of-fold (grouped by image).
    context_C : float, default=1.0
        Inverse L2 strength of the second-stage logistic regression, finite and > 0.
    layers : sequence of str, default=("head",)
        Backbone layers of the first stage ("transfer"; names from :data:`LAYER_BLOCKS`),
        each pooled over the patch and given its own logistic head (strength ``C``).
        More than one layer needs ``context``: the second stage weighs their logits (and
        the first layer's crop probability weights the row).
    inner_folds : int, default=5
        Grouped folds (over images) of the out-of-fold first-stage probabilities.
    epochs : int, default=40
        Training epochs of the "cnn" kind (ignored by "transfer").
    seed : int, default=0
        Seed of the augmentations and of the network initialisation.
    progress : bool, default=True
        Show tqdm progress bars while training.
    """

    def __init__(
        self,
        kind: str = "transfer",
        class_names: tuple[str, ...] | list[str] = ("crop", "weed"),
        *,
        C: float = 0.01,
        class_weight: str | None = None,
        augment: bool = True,
        tta: bool = True,
        context: tuple[str, ...] | list[str] = (),
        context_C: float = 1.0,
        layers: tuple[str, ...] | list[str] = ("head",),
        inner_folds: int = 5,
        epochs: int = 40,
        seed: int = 0,
        progress: bool = True,
    ):
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        check_class_names(class_names)  # ("ab" was the classes 'a' and 'b')
        for name, flag in (("augment", augment), ("tta", tta), ("progress", progress)):
            if not isinstance(flag, bool | np.bool_):  # ('no' was True)
                raise ValueError(f"{name} must be True or False, got {flag!r}")
        # (inf passed and meant no regularisation at all to scikit-learn, silently)
        validate_params("PlantClassifier", {"C": C}, {"C": Interval(float, 0, closed="right")})
        if class_weight not in ("balanced", None):
            raise ValueError(f"class_weight must be 'balanced' or None, got {class_weight!r}")
        if isinstance(epochs, bool) or not isinstance(epochs, (int, np.integer)) or epochs < 1:
            raise ValueError(f"epochs must be an integer >= 1, got {epochs!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
        from agbot_lite.weeds.plant_context import CONTEXT_NAMES

        unknown = [c for c in context if c not in CONTEXT_NAMES]
        if unknown or len(set(context)) != len(context):
            raise ValueError(
                f"context must be distinct names from {list(CONTEXT_NAMES)}, got {list(context)}"
            )
        if context and kind != "transfer":
            raise ValueError("context features need kind='transfer'")
        validate_params("PlantClassifier", {"context_C": context_C},
                        {"context_C": Interval(float, 0, closed="right")})
        if isinstance(inner_folds, bool) or not isinstance(inner_folds, (int, np.integer)) \
                or inner_folds < 2:  # 2.5 was truncated to 2
            raise ValueError(f"inner_folds must be an integer >= 2, got {inner_folds!r}")
        if (
            isinstance(layers, str)
            or not isinstance(layers, tuple | list)
            or not layers
            or any(name not in LAYER_BLOCKS for name in layers)
            or len(set(layers)) != len(layers)
        ):
            raise ValueError(
                f"layers must be a non-empty tuple of distinct names from "
                f"{list(LAYER_BLOCKS)}, got {layers!r}"
            )
        if tuple(layers) != ("head",) and kind != "transfer":
            raise ValueError(
                f"backbone layers other than ('head',) need kind='transfer', got kind={kind!r}"
            )
        if len(layers) > 1 and not context:
            raise ValueError(
                f"layers {list(layers)}: several layers need context features (the second "
                f"stage combines their logits)"
            )
        self.kind = kind
        self.class_names = tuple(class_names)
        self.C = float(C)
        self.class_weight = class_weight
        self.augment = bool(augment)
        self.tta = bool(tta)
        self.context = tuple(context)
        self.context_C = float(context_C)
        self.layers = tuple(layers)
        self.inner_folds = int(inner_folds)
        self.epochs = int(epochs)
        self.seed = int(seed)
        self.progress = bool(progress)
        self.head_ = None  # sklearn pipeline (transfer, first layer) or WeedClassifier (cnn)
        self.layer_heads_ = {}  # first-stage pipelines of the layers after the first
        self.context_head_ = None  # second-stage sklearn pipeline when context is used
        self.vegetation_ = None  # optional PixelVegetationModel, carried in the saved file
        self._backbone = None

    # -- geometry ---------------------------------------------------------------------
    @property
    def input_size(self) -> int:
        """Side in pixels of the patches the network sees (224 transfer, 150 cnn)."""
        return 224 if self.kind == "transfer" else 150

    # -- features -----------------------------------------------------------------------
    def embed(self, images: np.ndarray, desc: str = "features", batch: int = 32) -> np.ndarray:
        """Frozen EfficientNet-Lite0 embeddings of (N, S, S, 3) uint8 RGB patches, (N, 1280)."""
        import torch

        from agbot_lite.weeds.models import efficientnet_lite0, preprocess_batch

        if self._backbone is None:
            self._backbone = efficientnet_lite0(pretrained=True)
        out = []
        steps = range(0, len(images), batch)
        with torch.inference_mode():
            for i in tqdm(steps, desc=desc, disable=not self.progress, leave=False):
                x = preprocess_batch(images[i : i + batch], self.input_size, 0, "imagenet")
                out.append(self._backbone.features(torch.from_numpy(x)).numpy())
        return np.concatenate(out).astype(np.float64)

    def embed_layers(self, images: np.ndarray, desc: str = "features", batch: int = 32):
        """Pooled embeddings of ``self.layers`` for (N, S, S, 3) uint8 RGB patches, one
        backbone pass: a list of (N, C_layer) arrays in ``self.layers`` order."""
        if self.layers == ("head",):
            return [self.embed(images, desc=desc, batch=batch)]
        import torch

        from agbot_lite.weeds.models import efficientnet_lite0, preprocess_batch

        if self._backbone is None:
            self._backbone = efficientnet_lite0(pretrained=True)
        taps = tuple(LAYER_BLOCKS[name] for name in self.layers if LAYER_BLOCKS[name] is not None)
        out = {name: [] for name in self.layers}
        steps = range(0, len(images), batch)
        with torch.inference_mode():
            for i in tqdm(steps, desc=desc, disable=not self.progress, leave=False):
                x = preprocess_batch(images[i : i + batch], self.input_size, 0, "imagenet")
                pooled = self._backbone.pooled_features(torch.from_numpy(x), taps)
                by_block = dict(zip(taps + (None,), pooled, strict=True))
                for name in self.layers:
                    out[name].append(by_block[LAYER_BLOCKS[name]].numpy())
        return [np.concatenate(out[name]).astype(np.float64) for name in self.layers]

    def _heads(self) -> list:
        """First-stage heads in ``self.layers`` order."""
        return [self.head_] + [self.layer_heads_[name] for name in self.layers[1:]]

    def _check(self, images, labels=None):
        from agbot_lite.weeds.train import check_images

        images = check_images(np.asarray(images))
        if labels is None:
            return images, None
        labels = np.asarray(labels)
        if labels.shape != (len(images),) or not np.issubdtype(labels.dtype, np.integer):
            raise ValueError(f"labels must be ({len(images)},) integers, got {labels.shape}")
        if labels.min() < 0 or labels.max() >= len(self.class_names):
            raise ValueError(f"labels must be in 0..{len(self.class_names) - 1}")
        if len(np.unique(labels)) < 2:
            raise ValueError(
                f"need plants of at least two classes to train, got only "
                f"{self.class_names[int(labels[0])]!r}"
            )
        absent = [n for k, n in enumerate(self.class_names) if not (labels == k).any()]
        if absent:
            # the logistic head only has columns for the labels it saw: with classes (a, b, c)
            # and labels 0 and 2, its second column (c) was read as b
            raise ValueError(f"labels have no example of the class(es) {absent}: every class "
                             f"of class_names {list(self.class_names)} needs training patches")
        return images, labels.astype(np.int64)

    # -- training -------------------------------------------------------------------------
    def fit(self, images: np.ndarray, labels: np.ndarray, sites=None) -> PlantClassifier:
        """Train on (N, S, S, 3) uint8 RGB square patches with integer ``labels`` (N,).

        ``labels`` index ``class_names`` and must hold every class at least once.
        ``sites``: the plants' :class:`~agbot_lite.weeds.plant_context.PlantSites`
        (needed when ``context`` is set, ignored otherwise).
        """
        images, labels = self._check(images, labels)
        sites = self._check_sites(sites, len(images))
        if self.kind == "transfer":
            views = dihedral_views(images) if self.augment else [images]
            per_layer = self.embed_layers(
                np.concatenate(views), desc=f"features ({len(views)} views)"
            )
            heads = [self._fit_head(f, np.tile(labels, len(views))) for f in per_layer]
            self.head_ = heads[0]
            self.layer_heads_ = dict(zip(self.layers[1:], heads[1:], strict=True))
            if self.context:
                self._fit_context(
                    [f.reshape(len(views), len(images), -1) for f in per_layer], labels, sites
                )
        else:
            from agbot_lite.weeds.train import WeedClassifier

            self.head_ = WeedClassifier(
                "cnn",
                self.class_names,
                epochs=self.epochs,
                seed=self.seed,
                progress=self.progress,
                patience=max(8, self.epochs // 4),
            ).fit(images, labels)
        return self

    def _fit_head(self, features: np.ndarray, labels: np.ndarray, C: float | None = None):
        from sklearn.linear_model import LogisticRegression
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        C = self.C if C is None else C
        head = LogisticRegression(C=C, class_weight=self.class_weight, max_iter=3000)
        return make_pipeline(StandardScaler(), head).fit(features, labels)

    def _check_sites(self, sites, n: int):
        if not self.context:
            return None
        if sites is None:
            raise ValueError(
                f"this classifier uses context features {list(self.context)}: pass the "
                f"plants' PlantSites (a CWFID folder or a segmented image gives them)"
            )
        if len(sites) != n:
            raise ValueError(f"{len(sites)} plant sites for {n} patches")
        return sites

    def _context_input(self, stage1: list[np.ndarray], sites) -> np.ndarray:
        """Second-stage input: the chosen context columns and each layer's first-stage logit
        (``stage1``: one (N, 2) probability array per layer)."""
        from agbot_lite.weeds.plant_context import CONTEXT_NAMES

        # two classes: column 0 is the crop (the class the row is made of), column 1 weed;
        # the second-pass row weights the plants by the first layer's crop probability
        matrix = sites.matrix(crop_proba=stage1[0][:, 0])
        columns = [CONTEXT_NAMES.index(c) for c in self.context]
        logits = []
        for proba in stage1:
            p = np.clip(proba[:, 1], 1e-4, 1 - 1e-4)
            logits.append(np.log(p / (1 - p)))
        return np.column_stack([matrix[:, columns], *logits])

    def _fit_context(self, layer_views: list[np.ndarray], labels: np.ndarray, sites) -> None:
        """Second stage on out-of-fold first-stage probabilities (grouped by image).

        ``layer_views``: per layer, the (V, N, C) features of the V training views."""
        if len(self.class_names) != 2:
            raise ValueError("context features need exactly two classes (crop, weed)")
        oof = [np.zeros((len(labels), 2)) for _ in layer_views]
        for train, test in image_folds(sites.groups, self.inner_folds):
            if len(np.unique(labels[train])) < 2:  # a fold with one class: no evidence
                for k in range(len(layer_views)):
                    oof[k][test] = 0.5
                continue
            for k, view_features in enumerate(layer_views):
                head = self._fit_head(
                    view_features[:, train].reshape(-1, view_features.shape[2]),
                    np.tile(labels[train], len(view_features)),
                )
                oof[k][test] = self._average_views(head, view_features[:, test])
        self.context_head_ = self._fit_head(
            self._context_input(oof, sites), labels, C=self.context_C
        )

    def _average_views(self, head, view_features: np.ndarray) -> np.ndarray:
        """First-stage probabilities averaged over the views ``self.tta`` uses."""
        used = view_features if self.tta else view_features[:1]
        return np.mean([head.predict_proba(v) for v in used], axis=0)

    # -- inference ------------------------------------------------------------------------
    def predict_proba(self, images: np.ndarray, sites=None) -> np.ndarray:
        """Class probabilities (N, n_classes) of (N, S, S, 3) uint8 RGB square patches.

        ``sites``: the plants' :class:`~agbot_lite.weeds.plant_context.PlantSites`, needed
        when the classifier uses context.
        """
        if self.head_ is None:
            raise RuntimeError("this PlantClassifier is not trained yet: call fit() or load()")
        images, _ = self._check(images)
        sites = self._check_sites(sites, len(images))
        views = dihedral_views(images) if self.tta else [images]
        if self.kind == "transfer":
            per_layer = self.embed_layers(np.concatenate(views), desc="predict")
            probas = [
                head.predict_proba(f).reshape(len(views), len(images), -1).mean(axis=0)
                for head, f in zip(self._heads(), per_layer, strict=True)
            ]
        else:
            proba = np.concatenate([self.head_.predict_proba(v) for v in views])
            probas = [proba.reshape(len(views), len(images), -1).mean(axis=0)]
        if self.context and len(images):
            return self.context_head_.predict_proba(self._context_input(probas, sites))
        return probas[0]

    def predict(self, images: np.ndarray, sites=None) -> np.ndarray:
        """Predicted class indices (N,)."""
        return self.predict_proba(images, sites).argmax(axis=1)

    # -- persistence ----------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the trained classifier (and its vegetation model, if any) to ``path`` (its
        missing parent folders are created; a folder, or a parent that is a file, is refused
        by :func:`~agbot_lite.weeds.train.write_model_file`)."""
        import torch

        if self.head_ is None:
            raise RuntimeError("nothing to save: the PlantClassifier is not trained")
        from agbot_lite.vision.learned_vegetation import logistic_to_arrays

        def tensors(pipeline) -> dict:
            return {
                k: torch.from_numpy(np.asarray(v, np.float64 if k != "classes" else np.int64))
                for k, v in logistic_to_arrays(pipeline).items()
            }

        weights = tensors(self.head_) if self.kind == "transfer" else self.head_.model_.state_dict()
        payload = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "kind": self.kind,
            "class_names": list(self.class_names),
            "params": {
                "C": self.C,
                "tta": self.tta,
                "epochs": self.epochs,
                "seed": self.seed,
                "context": list(self.context),
                "context_C": self.context_C,
                "layers": list(self.layers),
                "inner_folds": self.inner_folds,
            },
            "weights": weights,
            "layer_weights": {name: tensors(h) for name, h in self.layer_heads_.items()},
            "context_weights": None if not self.context else tensors(self.context_head_),
            "vegetation": None if self.vegetation_ is None else self.vegetation_.to_dict(),
        }
        from agbot_lite.weeds.train import write_model_file

        return write_model_file(payload, path)  # (a folder or a missing parent: torch's errors)

    @classmethod
    def load(cls, path: str | Path) -> PlantClassifier:
        """Read a file written by :meth:`save`; a clear error when it is not one.

        Every stored head is checked against the file's class names and the features it
        reads (shapes, finite values), so a file for other classes or a damaged one is a
        ``ValueError`` naming it, not a model that predicts the wrong columns.
        """
        import torch

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no model file at {path}")
        try:
            payload = torch.load(path, map_location="cpu", weights_only=True)
        except Exception as error:  # noqa: BLE001 - any unpickling failure means "not ours"
            # (torch's message for a text file is a bare number: name the kind of failure)
            raise ValueError(f"{path} is not a plant classifier file (written by weeds-train): "
                             f"torch cannot read it ({type(error).__name__})") from error
        if not isinstance(payload, dict) or payload.get("format") != FORMAT:
            raise ValueError(f"{path} is not a plant classifier file (written by weeds-train)")
        version = payload.get("format_version")
        if isinstance(version, bool) or version not in READABLE_VERSIONS:
            raise ValueError(
                f"{path}: format version {version} unsupported (this agbot_lite reads "
                f"{list(READABLE_VERSIONS)}; retrain it with weeds-train)"
            )
        try:
            return cls._from_payload(path, payload)
        except KeyError as error:  # (a bare KeyError printed as 'params')
            raise ValueError(f"model file {path} has no {error} entry") from None
        except (AttributeError, IndexError, RuntimeError, TypeError, ValueError) as error:
            # the constructor's checks and torch's load_state_dict name no file
            message = str(error) if str(path) in str(error) else f"model file {path}: {error}"
            raise ValueError(message) from None

    @classmethod
    def _from_payload(cls, path: Path, payload: dict) -> PlantClassifier:
        """The classifier of a payload whose format and version are checked."""
        p = payload["params"]
        clf = cls(
            payload["kind"],
            payload["class_names"],
            C=p["C"],
            tta=p["tta"],
            context=tuple(p.get("context", ())),  # version 1 files have no context
            context_C=p.get("context_C", 1.0),
            layers=tuple(p.get("layers", ("head",))),  # versions 1-2: the head only
            inner_folds=p.get("inner_folds", 5),
            epochs=p["epochs"],
            seed=p["seed"],
            progress=False,
        )
        w = payload["weights"]
        if clf.kind == "transfer":
            from agbot_lite.vision.learned_vegetation import logistic_from_arrays

            n = len(clf.class_names)
            clf.head_ = logistic_from_arrays(_head_arrays(path, w, "head", n))
            stored = payload.get("layer_weights") or {}
            if sorted(stored) != sorted(clf.layers[1:]):
                raise ValueError(f"{path}: layer weights {sorted(stored)} do not match its layers")
            clf.layer_heads_ = {
                name: logistic_from_arrays(_head_arrays(path, stored[name], name, n))
                for name in clf.layers[1:]
            }
            if clf.context:  # one column per context feature and per layer's logit
                clf.context_head_ = logistic_from_arrays(
                    _head_arrays(path, payload["context_weights"], "context", n,
                                 len(clf.context) + len(clf.layers)))
        else:
            from agbot_lite.weeds.models import EndToEndCNN
            from agbot_lite.weeds.train import WeedClassifier, _check_weights

            head = WeedClassifier("cnn", clf.class_names, progress=False)
            net = EndToEndCNN(len(clf.class_names))
            # (torch's size-mismatch report runs over many lines and names no file)
            _check_weights(path, w, net.state_dict(), len(clf.class_names))
            missing, unexpected = net.load_state_dict(w, strict=False)
            if missing or unexpected:
                raise ValueError(f"{path}: the cnn weights do not fit model-1: missing "
                                 f"{missing}, unexpected {unexpected}")
            head.model_ = net.eval()
            clf.head_ = head
        if payload.get("vegetation") is not None:
            from agbot_lite.vision.learned_vegetation import PixelVegetationModel

            clf.vegetation_ = PixelVegetationModel.from_dict(payload["vegetation"])
        return clf


def _head_arrays(
    path: Path, stored: dict, what: str, n_classes: int, n_features: int | None = None
) -> dict:
    """The arrays of a stored logistic head, checked against the file's classes and the
    features it reads, ``n_features`` (None: as many as its ``mean`` has); a head for
    other classes predicted the wrong number of columns."""
    arrays = {k: np.asarray(stored[k].numpy()) for k in ("mean", "scale", "coef", "intercept",
                                                         "classes")}
    n_out = 1 if n_classes == 2 else n_classes
    if n_features is None:
        n_features = arrays["mean"].shape[0] if arrays["mean"].ndim == 1 else -1
    if arrays["classes"].tolist() != list(range(n_classes)):
        raise ValueError(f"{path}: the {what} weights are for the classes "
                         f"{arrays['classes'].tolist()}, the file lists {n_classes} class names")
    shapes = {"mean": (n_features,), "scale": (n_features,), "coef": (n_out, n_features),
              "intercept": (n_out,)}
    for key, shape in shapes.items():
        if arrays[key].shape != shape:
            raise ValueError(f"{path}: the {what} weight {key!r} has shape "
                             f"{arrays[key].shape}, expected {shape}")
        if not np.all(np.isfinite(arrays[key])):
            raise ValueError(f"{path}: the {what} weight {key!r} holds NaN or infinite values")
    return arrays


# ----------------------------------------------------------------------------- plant map
@dataclass(frozen=True)
class PlantMap:
    """Whole-image crop/weed map: ``labels`` (H, W) int32 blob index per pixel (0 = soil,
    k = blob k-1), ``boxes`` (B, 4) x, y, w, h in pixels, ``areas`` (B,) pixels,
    ``proba`` (B, n_classes) class probabilities of each blob, ``class_names``.

    Parameters
    ----------
    labels : numpy.ndarray
        ``(H, W)`` int32 blob index per pixel (0 = soil).
    boxes : numpy.ndarray
        ``(B, 4)`` int64 ``(x, y, w, h)`` px (OpenCV's component statistics, not the
        package's ``(x0, y0, x1, y1)``).
    areas : numpy.ndarray
        ``(B,)`` int64 pixels.
    proba : numpy.ndarray
        ``(B, n_classes)`` class probabilities.
    class_names : tuple of str
        Class names by index.
    """

    labels: np.ndarray
    boxes: np.ndarray
    areas: np.ndarray
    proba: np.ndarray
    class_names: tuple[str, ...]

    @property
    def predicted(self) -> np.ndarray:
        """Class index of each blob (B,)."""
        return self.proba.argmax(axis=1) if len(self.proba) else np.zeros(0, np.int64)


def plant_map(
    image: np.ndarray,
    vegetation: np.ndarray,
    classifier: PlantClassifier,
    margin: float = 0.1,
    min_area: int = 400,
) -> PlantMap:
    """Classify every vegetation blob of an (H, W, 3) uint8 RGB image.

    ``vegetation``: bool (H, W) mask (from a segmentation); blobs are its 8-connected
    components of at least ``min_area`` pixels, each cut as a square patch with
    ``margin`` (:func:`agbot_lite.datasets.cwfid.square_box`) and classified.  Touching
    plants form one blob and get one class: a limit of per-blob classification.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    vegetation : numpy.ndarray
        ``(H, W)`` bool vegetation mask.
    classifier : PlantClassifier
        Fitted (its ``input_size`` is the patch side; with ``context`` the blobs' sites are
        computed from the image).
    margin : float, default=0.1
        Patch margin, fraction of the blob's longer side on each side.
    min_area : int, default=400
        Smallest blob kept, pixels.

    Returns
    -------
    PlantMap
        Blobs, boxes and class probabilities.

    Raises
    ------
    ValueError
        A mask of another size than the image, or ``min_area`` not a finite number >= 0.
    TypeError
        ``classifier`` without a :class:`PlantClassifier`'s ``input_size``, ``class_names``
        and ``predict_proba``.
    """
    import cv2

    from agbot_lite.datasets.cwfid import crop_square, square_box

    # (NaN kept no blob: "no plant here", silently; '400' was a numpy ufunc error)
    validate_params("plant_map", {"min_area": min_area}, {"min_area": Interval(float, 0)})
    # None was an AttributeError on class_names after the blobs were cut; anything with the
    # classifier's three members works (the tests' colour rule, a user's own model)
    if not all(hasattr(classifier, a) for a in ("input_size", "class_names", "predict_proba")):
        raise TypeError(f"plant_map: classifier must be a fitted PlantClassifier (input_size, "
                        f"class_names, predict_proba), got {type(classifier).__name__}")
    mask = np.asarray(vegetation, bool)
    if mask.shape != image.shape[:2]:
        raise ValueError(f"vegetation mask {mask.shape} does not match the image {image.shape}")
    n, comp, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    keep = [k for k in range(1, n) if stats[k, cv2.CC_STAT_AREA] >= min_area]
    labels = np.zeros(mask.shape, np.int32)
    for j, k in enumerate(keep):
        labels[comp == k] = j + 1
    boxes = stats[keep, :4].astype(np.int64).reshape(-1, 4)
    areas = stats[keep, cv2.CC_STAT_AREA].astype(np.int64)
    if keep:
        size = classifier.input_size
        patches = np.stack([crop_square(image, *square_box(tuple(b), margin), size) for b in boxes])
        sites = None
        if getattr(classifier, "context", ()):
            from agbot_lite.weeds.plant_context import image_sites

            sites = image_sites(image, [labels == j + 1 for j in range(len(keep))])
        proba = (
            classifier.predict_proba(patches, sites) if sites else classifier.predict_proba(patches)
        )
    else:
        proba = np.zeros((0, len(classifier.class_names)))
    return PlantMap(labels, boxes, areas, proba, classifier.class_names)


def _weed_index(pmap: PlantMap, weed: str) -> int:
    """Index of the class ``weed`` in ``pmap``; a clear error naming the classes otherwise."""
    if weed not in pmap.class_names:
        # spray_area(weed="Weed") used to return an empty spray map, i.e. "no weed here"
        raise ValueError(f"weed class {weed!r} is not one of the map's classes "
                         f"{list(pmap.class_names)}")
    return pmap.class_names.index(weed)


def match_plants(pmap: PlantMap, plants, weed: str = "weed") -> dict:
    """Per-plant weed detection scores of a :class:`PlantMap` against annotated plants.

    Each annotated plant (``polygon``, ``type``) is assigned the blob covering most of its
    pixels (none: missed).  A plant counts as *called weed* when that blob is classified
    ``weed``; blobs covering no annotated plant that are called weed are false alarms.
    Returns counts and ``precision`` = true weeds called weed / all weed calls (plants
    and false-alarm blobs), ``recall`` = true weeds called weed / all weeds.

    Parameters
    ----------
    pmap : PlantMap
        The map.
    plants : iterable
        Annotated plants with ``polygon`` ``(K, 2)`` int px and ``type`` (str).
    weed : str, default="weed"
        The weed class name (must be in ``pmap.class_names``).

    Returns
    -------
    dict
        ``weeds_called``, ``crops_called_weed``, ``false_alarm_blobs``, ``weeds_missed``,
        ``plants_missed`` (int) and ``precision``, ``recall`` (float, NaN when undefined).
    """
    import cv2

    k_weed = _weed_index(pmap, weed)
    called = pmap.predicted == k_weed
    used = np.zeros(len(pmap.areas), bool)
    tp = fp = fn = missed = 0
    for plant in plants:
        layer = np.zeros(pmap.labels.shape, np.uint8)
        cv2.fillPoly(layer, [plant.polygon.reshape(-1, 1, 2)], 1)
        hits = np.bincount(pmap.labels[layer > 0], minlength=len(pmap.areas) + 1)[1:]
        is_weed = plant.type == weed
        if hits.sum() == 0:
            missed += 1
            fn += is_weed
            continue
        blob = int(hits.argmax())
        used[blob] = True
        if called[blob]:
            tp += is_weed
            fp += not is_weed
        else:
            fn += is_weed
    false_alarms = int((called & ~used).sum())
    fp += false_alarms
    return {
        "weeds_called": int(tp),
        "crops_called_weed": int(fp - false_alarms),
        "false_alarm_blobs": false_alarms,
        "weeds_missed": int(fn),
        "plants_missed": missed,
        "precision": tp / (tp + fp) if tp + fp else float("nan"),
        "recall": tp / (tp + fn) if tp + fn else float("nan"),
    }


def spray_area(pmap: PlantMap, buffer: int = 10, weed: str = "weed") -> np.ndarray:
    """Bool (H, W) area a spot sprayer covers: the boxes of the blobs called ``weed``,
    grown by ``buffer`` pixels on each side (nozzle footprint and positioning error).
    Its mean is the herbicide used relative to blanket spraying (which covers everything).

    Parameters
    ----------
    pmap : PlantMap
        The map.
    buffer : int, default=10
        Growth of every weed box on each side, pixels (>= 0).
    weed : str, default="weed"
        The weed class name.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` bool.

    Raises
    ------
    ValueError
        ``buffer`` not an integer >= 0, or ``weed`` not a class of the map.
    """
    if isinstance(buffer, bool) or not isinstance(buffer, (int, np.integer)) or buffer < 0:
        raise ValueError(f"buffer must be an integer >= 0 pixels, got {buffer!r}")
    k_weed = _weed_index(pmap, weed)
    h, w = pmap.labels.shape
    out = np.zeros((h, w), bool)
    for (x, y, bw, bh), k in zip(pmap.boxes, pmap.predicted, strict=True):
        if k == k_weed:
            out[max(0, y - buffer) : y + bh + buffer, max(0, x - buffer) : x + bw + buffer] = True
    return out
