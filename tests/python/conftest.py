"""A pytest run in which every test was skipped (a prerequisite missing) exits 77, which ctest
shows as skipped (SKIP_RETURN_CODE), instead of 0, which it would show as passed."""

SKIPPED = 77


def pytest_sessionfinish(session, exitstatus):
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if exitstatus == 0 and reporter is not None and reporter.stats.get("skipped") and not reporter.stats.get("passed"):
        session.exitstatus = SKIPPED
