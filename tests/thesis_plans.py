"""The action plans of the thesis's experiments (Chapter 7) and examples, one list per scenario:
what `peisplan plan --task` must find, and execution follows."""

EXPECTED_PLANS = {
    "exp3-smell-fridge": [
        "(goto pippi kitchen)",
        "(open fridge door)",
        "(dock-to pippi fridge)",
        "(smell pippi fridge)",
    ],
    "exp4-smell-fridge-astrid": [
        "(undock astrid charger)",
        "(goto astrid kitchen)",
        "(open fridge door)",
        "(dock-to astrid fridge)",
        "(smell astrid fridge)",
    ],
    "exp5-reconfigure": [
        "(goto pippi kitchen)",
        "(open fridge door)",
        "(dock-to pippi fridge)",
        "(smell pippi fridge)",
    ],
    "exp6-replan": ["(turn-on lamp kitchen)", "(dock-to pippi fridge)", "(smell pippi fridge)"],
    "exp7-fetch-book": [
        "(turn-on lamp kitchen)",
        "(goto astrid kitchen)",
        "(goto-position astrid table)",
        "(anchor astrid book1)",
        "(grasp astrid book1)",
        "(goto astrid living-room)",
        "(goto astrid bedroom)",
        "(goto-position astrid bed)",
        "(deliver astrid book1)",
    ],
    "exp8-get-milk": [
        "(goto astrid kitchen)",
        "(open fridge door)",
        "(dock-to astrid fridge)",
        "(pick-up fridge milk)",
        "(deliver fridge milk)",
        "(undock astrid fridge)",
        "(close fridge door)",
        "(goto astrid living-room)",
    ],
    "sec5.4.5-newspaper": [
        "(goto astrid living-room)",
        "(dock-to astrid entrance)",
        "(take astrid newspaper)",
        "(undock astrid entrance)",
        "(goto astrid bedroom)",
        "(dock-to astrid bed)",
        "(wake-up astrid johanna)",
    ],
}
