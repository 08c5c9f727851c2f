#!/usr/bin/env bash
echo "demo: not built yet (see README 'What works now')" >&2
exit 1
