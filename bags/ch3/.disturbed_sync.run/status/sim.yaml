detail: 'done: 1600 steps in 5.98 s (268 steps/s)'
exit_code: 0
node: /sim
state: DONE
