detail: 'done: 1600 steps in 15.94 s (100 steps/s)'
exit_code: 0
node: /sim
state: DONE
