detail: 'done: 2400 steps in 6.47 s (371 steps/s)'
exit_code: 0
node: /sim
state: DONE
