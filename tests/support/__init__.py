"""Helpers that several test modules share (no tests here): the bad-input machinery, the made-up
trees and the tree library's harness, the command lines' in-process calls, small URDF texts and
the matrix strategies. tests/conftest.py puts tests/ on sys.path, so ``from support import ...``."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]  # the checkout
