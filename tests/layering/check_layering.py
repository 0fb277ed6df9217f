#!/usr/bin/env python3
"""The layering rule of chorus, checked on the source tree:
  1. no file outside common/dds includes a Fast DDS header (fastdds/, fastrtps/, fastcdr/, or
     the types fastddsgen generates);
  2. no core header (common/include) includes CLI11, Fast DDS or the DDS layer;
  3. no core source (common/src) includes CLI11 or the DDS layer.
Usage: check_layering.py SOURCE_DIR        exit 0 when the rule holds, 1 naming each breach
       check_layering.py --self-test       plants breaches in a temporary tree, expects them found
"""
import os
import re
import sys
import tempfile

INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.M)
FAST_DDS = re.compile(r'^(fastdds|fastrtps|fastcdr)/|^(chorus|fastdds_statistics)(PubSubTypes)?\.h$')
CLI11 = re.compile(r'^CLI/')
DDS_LAYER = re.compile(r'^chorus/dds/|^chorus/cli_options\.hpp$')
SOURCE_SUFFIXES = ('.cpp', '.hpp', '.h', '.cc', '.cxx')
SKIPPED_DIRS = {'.git', 'build', 'generated'}


def source_files(root):
    for folder, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if d not in SKIPPED_DIRS and not d.startswith(('build', '.'))]
        for name in files:
            if name.endswith(SOURCE_SUFFIXES):
                path = os.path.join(folder, name)
                yield os.path.relpath(path, root).replace(os.sep, '/'), path


def breaches(root):
    found = []
    for rel, path in source_files(root):
        with open(path, encoding='utf-8', errors='replace') as f:
            includes = INCLUDE.findall(f.read())
        in_dds = rel.startswith('common/dds/')
        core_header = rel.startswith('common/include/')
        core_source = rel.startswith('common/src/')
        for inc in includes:
            if FAST_DDS.search(inc) and not in_dds:
                found.append(f'{rel}: includes Fast DDS header <{inc}> outside common/dds')
            if (core_header or core_source) and CLI11.search(inc):
                found.append(f'{rel}: the core includes CLI11 <{inc}>')
            if (core_header or core_source) and DDS_LAYER.search(inc):
                found.append(f'{rel}: the core includes a layer above it <{inc}>')
    return found


def self_test():
    planted = {
        'tools/monitor/bad.cpp': '#include <fastdds/dds/topic/Topic.hpp>\n',
        'tests/integration/bad.cpp': '#include "chorusPubSubTypes.h"\n',
        'common/include/chorus/bad.hpp': '#include <CLI/CLI.hpp>\n',
        'common/src/bad.cpp': '#include "chorus/dds/bus.hpp"\n',
        'common/dds/src/fine.cpp': '#include <fastdds/dds/topic/Topic.hpp>\n',
        'tools/fine.cpp': '#include <CLI/CLI.hpp>\n// #include <fastdds/x.hpp> is a comment\n',
    }
    with tempfile.TemporaryDirectory() as root:
        for rel, text in planted.items():
            os.makedirs(os.path.dirname(os.path.join(root, rel)), exist_ok=True)
            with open(os.path.join(root, rel), 'w') as f:
                f.write(text)
        found = sorted(b.split(':')[0] for b in breaches(root))
    expected = sorted(r for r in planted if '/bad.' in r)
    if found != expected:
        print(f'self-test FAILED: found {found}, expected {expected}')
        return 1
    print(f'self-test: all {len(expected)} planted breaches found, none in the allowed places')
    return 0


def main():
    if sys.argv[1:] == ['--self-test']:
        return self_test()
    if len(sys.argv) != 2 or not os.path.isdir(sys.argv[1]):
        print('usage: check_layering.py SOURCE_DIR | --self-test', file=sys.stderr)
        return 2
    found = breaches(sys.argv[1])
    for line in found:
        print(line)
    if found:
        print(f'{len(found)} breaches of the layering rule (see docs/design.md, "Layers")')
        return 1
    print('layering rule holds')
    return 0


if __name__ == '__main__':
    sys.exit(main())
