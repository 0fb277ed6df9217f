"""What the command-line tests share: running a program and loading a tool as a module."""
import argparse
import importlib.machinery
import importlib.util
import os
import subprocess
import sys


def run(*cmd, expect=None, timeout=120):
    """Runs `cmd` (its parts str()-ed), capturing text output; with `expect`, raises
    AssertionError (showing both outputs) unless the exit code is that."""
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout)
    if expect is not None and proc.returncode != expect:
        raise AssertionError(f"{cmd}: exit {proc.returncode}, expected {expect}\nstdout:{proc.stdout}\nstderr:{proc.stderr}")
    return proc


def load_tool(source, name):
    """The Python tool tools/NAME of the checkout `source`, loaded as a module."""
    path = os.path.join(source, "tools", name)
    loader = importlib.machinery.SourceFileLoader(name.replace("-", "_"), path)
    module = importlib.util.module_from_spec(importlib.util.spec_from_loader(loader.name, loader))
    loader.exec_module(module)
    return module


def parse_test_args(*required, switches=()):
    """The test script's own options (each of `required` takes a value; each of `switches` is a
    flag), parsed from sys.argv; returns them and the arguments left for unittest."""
    parser = argparse.ArgumentParser()
    for name in required:
        parser.add_argument(name, required=True)
    for name in switches:
        parser.add_argument(name, action="store_true")
    args, rest = parser.parse_known_args()
    return args, [sys.argv[0]] + rest
