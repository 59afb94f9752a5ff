#!/usr/bin/python3
"""The ctest fixture of the validators (validators.make_meshes): the images and meshes of every
example and test scene, written once into WORK_DIR for every validator script to read
(validator_common.Run.make_meshes says what and how).

usage: make_meshes.py CEDAR SOURCE_DIR WORK_DIR WORK_DIR   (the work directory is the meshes'
directory: the validators read it)
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from validator_common import Run  # noqa: E402

run = Run("make_meshes.py")
print(f"make_meshes: {len(run.make_meshes())} mesh files in {run.work}")
