detail: 'done: 1600 steps in 21.66 s (74 steps/s)'
exit_code: 0
node: /sim
state: DONE
