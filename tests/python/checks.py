"""The check harness of the Python test scripts: every check prints a line
(`ok   NAME`, or `FAIL NAME` with the traceback), none stops the others, and
the closing line `N passed, M failed` is what tests/python_tools.rs reads."""

import traceback


class Checks:
    def __init__(self) -> None:
        self.passed = 0
        self.failed: list[str] = []

    def check(self, name: str, body) -> None:
        try:
            body()
            self.passed += 1
            print(f"ok   {name}")
        except Exception:  # noqa: BLE001 - every failure is reported, none stops the others
            self.failed.append(name)
            print(f"FAIL {name}\n{traceback.format_exc()}")

    def summary(self) -> int:
        """Prints the closing line; the exit status to return."""
        print(f"{self.passed} passed, {len(self.failed)} failed")
        return 1 if self.failed else 0
