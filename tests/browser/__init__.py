"""Real-browser tests (Chromium through Playwright): see conftest.py."""
