"""Packaging tests: the installed and the packaged chorus run from wherever they are put.
  install  cmake --install into a temporary prefix, move the prefix, run the moved binaries
  deb      build the .deb (CPack, reusing the build tree), unpack it with dpkg-deb -x, run it, lintian
  version  --version of every installed executable; the version recorded in summary.json
Run by ctest: test_package.py TEST --build DIR --source DIR --work DIR --domain N ..."""
import argparse
import glob
import os
import re
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
from chorus_processes import Harness, Skip, TestFailure, check, expect_exit, load_json  # noqa: E402

EXIT_TIMEOUT = 120


def run(argv, timeout=600, env=None):
    """(exit code, stdout+stderr) of argv."""
    p = subprocess.run([str(a) for a in argv], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=timeout, env=env)
    return p.returncode, p.stdout


def clean_env():
    """The environment without CHORUS_DATA_DIR: the binaries must find their data themselves."""
    env = dict(os.environ)
    env.pop("CHORUS_DATA_DIR", None)
    return env


def version_line(args, program):
    """The regex --version of `program` must match, with the build's versions."""
    return r"^%s chorus %s \(git ([0-9A-Za-z.+_-]+)\), Fast DDS %s$" % (
        re.escape(program), re.escape(args.version), re.escape(args.fastdds))


def smoke(args, bin_dir, work, domain):
    """chorus-experiment on its default maze, then an actor and a learner over DDS with the
    default profiles, all from bin_dir; checks their result files and the versions in them."""
    os.environ.pop("CHORUS_DATA_DIR", None)
    prefix = os.path.dirname(bin_dir)
    exp_out = os.path.join(work, "experiment")
    code, out = run([os.path.join(bin_dir, "chorus-experiment"), "--steps", 2000, "--trials", 1, "--eval-every",
                     1000, "--methods", "fixed", "--out", exp_out], timeout=EXIT_TIMEOUT)
    check(code == 0, "moved chorus-experiment exited %d:\n%s" % (code, out[-3000:]))
    summary = load_json(os.path.join(exp_out, "summary.json"))
    check(summary["config"]["maze"].startswith(prefix + "/share/chorus/envs/"),
          "the default maze was not found in the moved prefix: " + summary["config"]["maze"])
    check(summary["chorus_version"]["chorus"] == args.version, "summary.json version %s" % summary["chorus_version"])
    with Harness(bin_dir, os.path.join(work, "dds"), domain) as h:
        learner = h.start("goal0", "chorus-learner", "--task", "goal0", "--out", h.out("goal0"))
        actor = h.start("actor", "chorus-actor", "--behavior", "fixed", "--steps", 3000, "--wait-learners", 1,
                        "--out", h.out("actor"))
        expect_exit(actor, 0, EXIT_TIMEOUT)
        expect_exit(learner, 0, EXIT_TIMEOUT)
        final = load_json(os.path.join(h.out("goal0"), "final_params.json"))
        check(final["finished_by"] == "end_of_stream" and final["steps"] == 3000,
              "learner: finished by %s after %s steps" % (final["finished_by"], final["steps"]))
        actor_json = load_json(os.path.join(h.out("actor"), "actor.json"))
        check(actor_json["chorus_version"] == final["chorus_version"] == summary["chorus_version"],
              "versions differ: actor %s, learner %s, experiment %s" % (actor_json["chorus_version"], final["chorus_version"],
                                                                         summary["chorus_version"]))
    print("PASS smoke from %s: experiment on %s, actor and learner over domain %d (version %s)" % (
        bin_dir, os.path.basename(summary["config"]["maze"]), domain, summary["chorus_version"]["revision"]))


def check_no_source_path(root, source):
    """No installed file under root holds the absolute path of the checkout."""
    needle = os.path.realpath(source).encode()
    holders = []
    for dirpath, _, files in os.walk(root):
        for name in files:
            path = os.path.join(dirpath, name)
            if not os.path.islink(path):
                with open(path, "rb") as f:
                    if needle in f.read():
                        holders.append(os.path.relpath(path, root))
    check(not holders, "installed files hold the source path %s: %s" % (needle.decode(), holders))
    print("PASS no installed file holds the source path %s" % needle.decode())


def test_install(args):
    """cmake --install into a prefix, move the prefix, run from the moved copy."""
    stage, moved = os.path.join(args.work, "stage"), os.path.join(args.work, "moved", "prefix")
    code, out = run(["cmake", "--install", args.build, "--prefix", stage])
    check(code == 0, "cmake --install failed (%d):\n%s" % (code, out[-3000:]))
    for program in args.programs:
        check(os.access(os.path.join(stage, "bin", program), os.X_OK), "not installed: bin/" + program)
    for path in ["libexec/chorus/check-identity", "libexec/chorus/make-identities", "share/chorus/envs/kimura24.maze",
                 "share/chorus/qos/chorus-shm-udp.xml", "share/chorus/launch/maze-4tasks.yaml",
                 "lib/systemd/system/chorus-actor.service", "share/doc/chorus/README.md", "etc/chorus/chorus.env"]:
        check(os.path.exists(os.path.join(stage, path)), "not installed: " + path)
    os.makedirs(os.path.dirname(moved))
    shutil.copytree(stage, moved, symlinks=True)
    shutil.rmtree(stage)  # nothing may lead back to the first place
    check_no_source_path(moved, args.source)
    smoke(args, os.path.join(moved, "bin"), os.path.join(args.work, "run"), args.domain)
    python_dir = os.path.join(moved, "lib", "python3", "dist-packages")
    if os.path.isdir(python_dir):  # the Python module finds the default maze in the moved prefix too
        code, out = run(["/usr/bin/python3", "-c", "import chorus; chorus.make('maze').reset(); print(chorus.__file__)"],
                        timeout=60, env=dict(clean_env(), PYTHONPATH=python_dir))
        check(code == 0 and out.strip().startswith(python_dir), "the moved Python module: exit %d\n%s" % (code, out))
        print("PASS the moved Python module made the default maze: %s" % out.strip())
    code, out = run([os.path.join(moved, "bin", "chorus-actor"), "--steps", 1], env=dict(clean_env(),
                    CHORUS_DATA_DIR=os.path.join(args.work, "nowhere")))
    check(code == 2 and "nowhere/qos/chorus-shm-udp.xml" in out and "CHORUS_DATA_DIR" in out,
          "a missing CHORUS_DATA_DIR: exit %d, expected 2 naming the place looked:\n%s" % (code, out))
    print("PASS a CHORUS_DATA_DIR without the data: exit 2, %s" % out.strip().splitlines()[-1])


def deb_field(deb, field):
    """The control field `field` of package file `deb`."""
    code, out = run(["dpkg-deb", "--field", deb, field])
    check(code == 0, "dpkg-deb --field %s failed:\n%s" % (field, out))
    return out.strip()


def check_containerfile(args, deb):
    """deploy/container/Containerfile copies and installs exactly the package CPack built."""
    with open(os.path.join(args.source, "deploy", "container", "Containerfile")) as f:
        text = f.read()
    named = set(re.findall(r"chorus_[0-9A-Za-z.+~-]+_[a-z0-9]+\.deb", text))
    check(named == {os.path.basename(deb)}, "the Containerfile names %s, CPack built %s" % (sorted(named),
                                                                                         os.path.basename(deb)))
    check(re.search(r"^FROM debian:bookworm-slim", text, re.M), "the Containerfile is not FROM debian:bookworm-slim")
    check(re.search(r"apt-get install[^\n]*\./" + re.escape(os.path.basename(deb)), text),
          "the Containerfile does not apt-get install ./" + os.path.basename(deb))
    print("PASS the Containerfile installs %s" % os.path.basename(deb))


def test_deb(args):
    """cmake --build --target package, dpkg-deb -x, smoke test from the unpacked root, lintian."""
    for tool in ["dpkg-deb", "dpkg-shlibdeps", "lintian"]:
        if not shutil.which(tool):
            raise Skip("no " + tool + " (Debian packages dpkg-dev, lintian: tools/bootstrap)")
    code, out = run(["cmake", "--build", args.build, "--target", "package"], timeout=1800)
    check(code == 0, "the package target failed (%d):\n%s" % (code, out[-3000:]))
    debs = glob.glob(os.path.join(args.build, "chorus_%s_*.deb" % args.version))
    check(len(debs) == 1, "expected one chorus_%s_*.deb in the build tree, found %s" % (args.version, debs))
    deb = debs[0]
    depends = deb_field(deb, "Depends")
    for needed in ["libfastrtps", "fastdds-tools", "adduser", "libjs-chart.js"]:
        check(needed in depends, "Depends lacks %s: %s" % (needed, depends))
    control = os.path.join(args.work, "control")
    code, out = run(["dpkg-deb", "-e", deb, control])
    check(code == 0, "dpkg-deb -e failed:\n" + out)
    with open(os.path.join(control, "conffiles")) as f:
        check(f.read().split() == ["/etc/chorus/chorus.env"], "conffiles is not /etc/chorus/chorus.env")
    with open(os.path.join(control, "postinst")) as f:
        check("adduser --system" in f.read(), "postinst does not create the chorus system user")
    root = os.path.join(args.work, "root")
    code, out = run(["dpkg-deb", "-x", deb, root])
    check(code == 0, "dpkg-deb -x failed:\n" + out)
    check(os.path.isfile(os.path.join(root, "etc", "chorus", "chorus.env")), "the package has no /etc/chorus/chorus.env")
    check_no_source_path(root, args.source)
    smoke(args, os.path.join(root, "usr", "bin"), os.path.join(args.work, "run"), args.domain)
    check_containerfile(args, deb)
    code, out = run(["lintian", "--tag-display-limit", "0", deb], timeout=600)
    errors = [line for line in out.splitlines() if line.startswith("E:")]
    check(not errors, "lintian reports errors:\n" + "\n".join(errors))
    warnings = sorted({line.split()[2] for line in out.splitlines() if line.startswith("W:")})
    print("PASS lintian: no errors; warnings (each explained in docs/packaging.md): %s" % ", ".join(warnings))
    with open(os.path.join(args.source, "docs", "packaging.md")) as f:
        doc = f.read()
    missing = [w for w in warnings if w not in doc]
    check(not missing, "lintian warnings not explained in docs/packaging.md: %s" % missing)


def test_version(args):
    """--version of every installed executable; summary.json and final_params.json record it."""
    revisions = set()
    for program in args.programs:
        code, out = run([os.path.join(args.bin, program), "--version"], timeout=30)
        match = re.match(version_line(args, program), out.strip())
        check(code == 0 and match, "%s --version: exit %d, %r (expected %s)" % (program, code, out,
                                                                                version_line(args, program)))
        revisions.add(match.group(1))
    check(len(revisions) == 1, "the executables report different revisions: %s" % revisions)
    revision = revisions.pop()
    code, describe = run(["git", "-C", args.source, "describe", "--always", "--abbrev=12"])
    if code == 0:  # built from this checkout's HEAD (rebuild after a commit)
        check(revision.replace("-dirty", "") == describe.strip(), "revision %s is not HEAD %s" % (revision, describe))
    out_dir = os.path.join(args.work, "experiment")
    code, out = run([os.path.join(args.bin, "chorus-experiment"), "--steps", 1000, "--trials", 1, "--eval-every",
                     500, "--methods", "fixed", "--out", out_dir], timeout=120)
    check(code == 0, "chorus-experiment exited %d:\n%s" % (code, out[-2000:]))
    expected = {"chorus": args.version, "revision": revision, "fastdds": args.fastdds}
    for name in ["summary.json", "final_params.json"]:
        got = load_json(os.path.join(out_dir, name)).get("chorus_version")
        check(got == expected, "%s records version %s, --version says %s" % (name, got, expected))
    print("PASS --version of %d executables: %s %s (git %s), Fast DDS %s; summary.json and final_params.json agree"
          % (len(args.programs), "chorus", args.version, revision, args.fastdds))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("test", choices=["install", "deb", "version"])
    parser.add_argument("--build", required=True)
    parser.add_argument("--bin", required=True)
    parser.add_argument("--source", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--domain", type=int, required=True)
    parser.add_argument("--version", required=True)
    parser.add_argument("--fastdds", required=True)
    parser.add_argument("--programs", required=True, help="comma-separated installed executables")
    args = parser.parse_args()
    args.programs = [p for p in args.programs.split(",") if p]
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    try:
        {"install": test_install, "deb": test_deb, "version": test_version}[args.test](args)
    except Skip as e:
        print("SKIP %s: %s" % (args.test, e))
        return 77
    except TestFailure as e:
        print("FAIL %s: %s" % (args.test, e))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
