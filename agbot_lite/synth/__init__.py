"""Generators with exact ground truth: fields, weeds, drives, classifier streams.

A module here that defines ``SAMPLE_GROUP`` (a folder name) and
``make_samples(folder: pathlib.Path) -> list[pathlib.Path]`` contributes that group to
``data/samples`` through ``python -m agbot_lite make-samples``.
"""
