detail: 'done: 1600 steps in 7.78 s (206 steps/s)'
exit_code: 0
node: /sim
state: DONE
