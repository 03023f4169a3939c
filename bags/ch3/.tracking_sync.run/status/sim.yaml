detail: 'done: 1600 steps in 7.52 s (213 steps/s)'
exit_code: 0
node: /sim
state: DONE
