"""Checks the deployment files: deploy/systemd units with `systemd-analyze verify`, deploy/k8s
manifests with chorus-check-manifests. Each check also runs on a broken copy (control): it
must complain there. The units' identity pre-checks run everywhere; without systemd-analyze
the test then exits 77 (skipped), never 0."""
import argparse
import glob
import os
import shutil
import subprocess
import sys


def verify_units(unit_dir):
    """(exit code, output) of systemd-analyze verify on the units of unit_dir."""
    units = sorted(glob.glob(os.path.join(unit_dir, "*.service")))
    units = [u for u in units if not u.endswith("@.service")]
    p = subprocess.run(["systemd-analyze", "verify"] + units, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True, timeout=60)
    return p.returncode, p.stdout.strip()


def copy_units(args, target, edit=lambda text: text):
    """The units, with the install paths mapped to this tree, in `target` (+ an instance)."""
    shutil.rmtree(target, ignore_errors=True)
    os.makedirs(target)
    for unit in glob.glob(os.path.join(args.source, "deploy", "systemd", "*.service")):
        with open(unit) as f:
            text = f.read()
        text = text.replace("/usr/bin/chorus-", args.bin + "/chorus-")
        text = text.replace("/usr/libexec/chorus/", os.path.join(args.source, "deploy", "security") + "/")
        with open(os.path.join(target, os.path.basename(unit)), "w") as f:
            f.write(edit(text))
    os.symlink("chorus-learner@.service", os.path.join(target, "chorus-learner@goal0.service"))


def pre_check(unit, profiles):
    """Runs the unit's ExecStartPre= as systemd would ($$ -> $) with CHORUS_PROFILES=profiles."""
    import shlex
    with open(unit) as f:
        line = [l for l in f.read().splitlines() if l.startswith("ExecStartPre=")][0]
    argv = shlex.split(line[len("ExecStartPre="):].replace("$$", "$"))
    p = subprocess.run(argv, env=dict(os.environ, CHORUS_PROFILES=profiles), stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True, timeout=30)
    return p.returncode, p.stdout.strip()


def test_pre_check(args, unit):
    """The identity check before start: passes plain and intact secure profiles, stops a
    tampered one with the reason."""
    ids = os.path.join(args.work, "identities")
    shutil.rmtree(ids, ignore_errors=True)
    subprocess.run([os.path.join(args.source, "deploy", "security", "make-identities"), "--out", ids, "actor"],
                   check=True, stdout=subprocess.DEVNULL, timeout=60)
    secure = os.path.join(ids, "actor", "profiles.xml")
    results = {"plain": pre_check(unit, os.path.join(args.source, "deploy", "qos", "chorus-udp.xml")),
               "secure": pre_check(unit, secure)}
    signed = os.path.join(ids, "actor", "permissions.p7s")
    with open(signed) as f:
        text = f.read()
    with open(signed, "w") as f:
        f.write(text.replace("<topic>chorus/params</topic>", "<topic>chorus/learner_status</topic>"))
    results["tampered"] = pre_check(unit, secure)
    ok = (results["plain"] == (0, "") and results["secure"][0] == 0 and results["tampered"][0] == 1
          and "signature does not verify" in results["tampered"][1])
    return ok, results


def test_systemd(args):
    good = os.path.join(args.work, "units")
    copy_units(args, good)
    # The identity checks before start need no systemd: they run (and may fail) everywhere.
    for unit in ["chorus-actor.service", "chorus-learner@.service"]:
        ok, results = test_pre_check(args, os.path.join(good, unit))
        if not ok:
            print("FAIL systemd: %s ExecStartPre: %s" % (unit, results))
            return 1
    if not shutil.which("systemd-analyze"):
        print("SKIP systemd: ExecStartPre checks passed, but no systemd-analyze to verify the units")
        return 77
    code, out = verify_units(good)
    if code != 0 or out:
        print("FAIL systemd: systemd-analyze verify (exit %d):\n%s" % (code, out))
        return 1
    broken = os.path.join(args.work, "broken")
    copy_units(args, broken, lambda t: t.replace("Restart=on-failure", "Restart=sometimes"))
    code, said = verify_units(broken)
    if code == 0 and not said:
        print("FAIL systemd: verify accepted Restart=sometimes (the check is blind)")
        return 1
    print("PASS systemd: %d units verified clean; the broken control was flagged: %s; ExecStartPre passes plain "
          "and intact secure profiles and stops a tampered one: %s" % (
              len(glob.glob(os.path.join(good, "*.service"))) - 1, said.splitlines()[0],
              results["tampered"][1].splitlines()[-1]))
    return 0


def check(args, files):
    p = subprocess.run([args.checker] + files, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=30)
    return p.returncode, p.stdout.strip()


def test_k8s(args):
    files = sorted(glob.glob(os.path.join(args.source, "deploy", "k8s", "*.yaml")))
    code, out = check(args, files)
    if code != 0:
        print("FAIL k8s: %s" % out)
        return 1
    os.makedirs(args.work, exist_ok=True)
    broken = []
    for f in files:
        target = os.path.join(args.work, os.path.basename(f))
        with open(f) as src, open(target, "w") as dst:
            dst.write(src.read().replace("key: learner-goal1.key.pem", "key: learner-goal1.keys.pem"))
        broken.append(target)
    bad_code, said = check(args, broken)
    if bad_code == 0:
        print("FAIL k8s: the checker accepted a volume item naming an undeclared Secret key")
        return 1
    code, problem = check_k8s_commands(args, files)
    if code:
        print("FAIL k8s: %s" % problem)
        return 1
    print("PASS k8s: %s; the broken control was flagged: %s; %s" % (out, said.splitlines()[0], problem))
    return 0


def check_k8s_commands(args, files):
    """Runs the actor's and learners' container commands with stub binaries (plain and
    CHORUS_SECURE=true); (0, summary) when each picks the right profiles, task and discovery."""
    p = subprocess.run([args.checker, "--commands"] + files, stdout=subprocess.PIPE, text=True, timeout=30)
    commands = {line.split("\t")[0]: line.split("\t")[1:] for line in p.stdout.splitlines()}
    stubs = os.path.join(args.work, "stubs")
    os.makedirs(stubs, exist_ok=True)
    for exe in ["chorus-actor", "chorus-learner"]:
        with open(os.path.join(stubs, exe), "w") as f:
            f.write('#!/bin/sh\necho "$0 $* ROS_DISCOVERY_SERVER=${ROS_DISCOVERY_SERVER:-unset}"\n')
        os.chmod(os.path.join(stubs, exe), 0o755)
    expect = {("chorus-actor", "false"): ["chorus-actor", "--profiles /plain.xml", "=chorus-discovery:11811"],
              ("chorus-actor", "true"): ["--profiles /etc/chorus/security/actor/profiles.xml", "=unset"],
              ("chorus-learner", "false"): ["chorus-learner", "--task goal2 ", "--profiles /plain.xml",
                                            "=chorus-discovery:11811"],
              ("chorus-learner", "true"): ["--task goal2 ", "--profiles /etc/chorus/security/learner-goal2/profiles.xml",
                                           "=unset"]}
    for (name, secure), needles in expect.items():
        if name not in commands:
            return 1, "no workload " + name
        env = dict(os.environ, PATH=stubs + ":" + os.environ["PATH"], HOSTNAME="chorus-learner-2", CHORUS_DOMAIN="0",
                   CHORUS_PROFILES="/plain.xml", ROS_DISCOVERY_SERVER="chorus-discovery:11811", CHORUS_SECURE=secure)
        out = subprocess.run(commands[name], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             timeout=30).stdout
        missing = [n for n in needles if n not in out]
        if missing:
            return 1, "%s (CHORUS_SECURE=%s) ran %r: no %s" % (name, secure, out.strip(), missing)
    return 0, "container commands pick profiles, task and discovery as intended (plain and secure)"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("test", choices=["systemd", "k8s"])
    parser.add_argument("--bin", required=True)
    parser.add_argument("--checker", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--source", required=True)
    args = parser.parse_args()
    args.bin, args.checker, args.work = (os.path.abspath(x) for x in (args.bin, args.checker, args.work))
    return {"systemd": test_systemd, "k8s": test_k8s}[args.test](args)


if __name__ == "__main__":
    sys.exit(main())
